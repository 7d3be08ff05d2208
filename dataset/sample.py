"""One dataset sample: ground truth + images of a scene, written as a folder that appears only when complete."""

from __future__ import annotations

import os
import shutil
import socket
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal

import numpy as np

from clearstereo import sample_format
from clearstereo.colour import linear_to_srgb
from clearstereo.fileio import atomic_write, atomic_write_text, write_exr, write_json
from clearstereo.groundtruth import GroundTruth, compute_ground_truth
from clearstereo.groundtruth.compute import material_table, material_template
from clearstereo.provenance import library_versions
from clearstereo.render.camera import develop
from clearstereo.scenes.description.scene import Scene


def versions() -> dict:
    """The versions a sample's meta.json records (those its bytes depend on)."""
    return library_versions(("clearstereo", "numpy", "embreex", "mitsuba", "drjit", "openexr", "pillow"))


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    return np.floor(linear_to_srgb(linear) * 255.0 + 0.5).astype(np.uint8)


ASSETS = "assets"  # <dataset>/assets/: copies of the user files the scenes read


def portable_scene_json(scene: Scene, folder: Path) -> str:
    """scene.json text in which every user file (mesh, image texture) is a copy under <dataset>/assets/, named
    by its content, and referred to relative to the sample folder: a moved or copied dataset still re-renders.
    Scenes without user files are written exactly as `scene.to_json()`."""
    import copy

    files = scene.user_files()
    if not files:
        return scene.to_json()
    portable = copy.deepcopy(scene)
    root = folder.parent.parent
    copies: dict[str, str] = {}  # one copy per file (a .blend world is named by every one of its parts)
    for path, set_path in portable.user_files():
        if path not in copies:
            copies[path] = os.path.relpath(_asset(Path(path), root), folder)
        set_path(copies[path])
    return portable.to_json()


def _asset(src: Path, root: Path) -> Path:
    import hashlib

    data = src.read_bytes()
    if src.suffix.lower() == ".gltf":
        from clearstereo.gltf import external_files, read_gltf

        beside = external_files(read_gltf(src))
        if beside:  # a .gltf and the buffers and images it names, copied together into one folder
            h = hashlib.sha256(data)
            for name in beside:
                h.update(name.encode() + b"\0" + (src.parent / name).read_bytes())
            folder = root / ASSETS / f"{h.hexdigest()[:16]}-{src.stem}"
            for name in [*beside, src.name]:
                if not (folder / name).exists():
                    (folder / name).parent.mkdir(parents=True, exist_ok=True)
                    atomic_write(folder / name, lambda tmp, name=name: tmp.write_bytes((src.parent / name).read_bytes()))
            return folder / src.name
    dst = root / ASSETS / f"{hashlib.sha256(data).hexdigest()[:16]}-{src.name}"
    if not dst.exists():  # content-addressed: shards writing the same file at once write the same bytes
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.suffix.lower() == ".blend":  # with the images it reads packed in (named by the user's file)
            from clearstereo.scenes.worlds.blendfile import packed_copy

            packed_copy(src, dst)
        else:
            atomic_write(dst, lambda tmp: tmp.write_bytes(data))
    return dst


def _write_views(folder: Path, views: dict, linear: dict | None, storage: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for view in ("left", "right"):
        sample_format.write(folder, view, views[view], storage)
        if linear is not None:
            rgb = {c: linear[view][..., k] for k, c in enumerate("RGB")}
            write_exr(folder / f"{view}.exr", rgb, compression="zstd" if storage == "compact" else "zip")


def _lighting(scene: Scene) -> dict:
    """What lights an illumination: its lights, environment and emitter radiances (scene.json's geometry)."""
    from clearstereo.schema import to_dict

    emitters = {o.material: list(scene.materials[o.material].color) for o in scene.objects if scene.materials[o.material].kind == "emitter"}
    return {"lights": to_dict(scene.lights), "environment": to_dict(scene.environment), "emitters": emitters}


def materials_meta(scene: Scene) -> dict:
    """{id: {key, template, class}} for the ids of material_left.png (a .blend world's also name the material and
    where its class came from)."""
    from clearstereo.materials.spec import material_class

    world = {v["key"]: (name, v["from"]) for name, v in scene.info.get("world", {}).get("materials", {}).items()}
    out = {}
    for i, k in enumerate(material_table(scene)):
        out[str(i + 1)] = {"key": k, "template": material_template(k), "class": material_class(scene.materials[k])}
        if k in world:  # a .blend world's material: its name and what its class came from
            out[str(i + 1)].update(blend_material=world[k][0], **{"from": world[k][1]})
    return out


def plugin_packages(scene: Scene) -> dict[str, str]:
    """{package: version} of the plugins whose families or material templates the scene drew (clearstereo.plugins)."""
    from clearstereo import plugins
    from clearstereo.materials.library import template_plugin
    from clearstereo.scenes.description.families import FAMILIES

    used = [FAMILIES.plugin(o.family) for o in scene.objects if o.family in FAMILIES]
    used += [template_plugin(material_template(k)) for k in scene.materials]
    return plugins.packages([p for p in used if p is not None])


def write_ground_truth(folder: Path, gt: GroundTruth, storage: str = "standard", labels=sample_format.OPTIONAL_LABELS) -> None:
    for f in sample_format.FILES:
        if not f.ground_truth or (f.optional and f.optional not in labels):
            continue
        value = (gt.layers_disp, gt.layers_class, gt.layers_instance) if f.key == "disp_left_layers" else getattr(gt, f.key)
        sample_format.write(folder, f.key, value, storage)


# A sample is written into a temp folder beside its final one and renamed; an --overwrite swaps the old one
# out under a second name first. Leftovers of a killed run carry these names (dataset.manifest.clean_temp).
TEMP, OLD = ".tmp-", ".old-"


def leftover(path: Path) -> tuple[str, str] | None:
    """(TEMP or OLD, the sample's folder name) for a leftover's folder, else None."""
    for kind in (TEMP, OLD):
        if path.name.startswith(kind):
            return kind, path.name[len(kind) :].split("-")[0]
    return None


def _ground_truth_files(folder: Path, scene: Scene, meshes, storage: str, labels) -> float:
    """Write the ground truth of `scene` into `folder`; returns the time its computation took."""
    t = time.perf_counter()
    gt = compute_ground_truth(scene, meshes)
    seconds = time.perf_counter() - t
    write_ground_truth(folder, gt, storage, labels)
    return seconds


def render_sample(
    final: Path,
    scene: Scene,
    backend,
    render_seed: int,
    meta: dict,
    exr: bool = False,
    relit: list[Scene] = (),
    ground_truth: Literal["beside", "before", "skip"] = "beside",
    storage: str = "standard",
    labels=sample_format.OPTIONAL_LABELS,
) -> dict:
    """Render `scene` into the folder `final` atomically (temp folder, then rename). Returns the timings.
    `relit`: the same scene under further illuminations (scenes.samplers.illumination), rendered into
    illuminations/<k>/ with the ground truth of `scene`, which they share. `ground_truth`: computed in a
    thread beside the renderer, or before it (as it used to run; the files are the same), or skipped (a
    bench's measure of what the ground truth costs a pair: the folder then has no labels). `storage` and
    `labels`: how the files are stored and which optional labels are written (sample_format)."""
    beside = ground_truth == "beside"
    final = Path(final)
    tmp = final.with_name(f"{TEMP}{final.name}-{socket.gethostname()}-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    try:
        t0 = time.perf_counter()
        meshes = scene.world_meshes()
        t1 = time.perf_counter()
        # The ground truth (computed and written) in a thread beside the renderer: both are numpy and C++ that
        # let the other run, and the renderer's single-threaded scene translation (textures) leaves a core free.
        with ThreadPoolExecutor(1, thread_name_prefix="ground-truth") as pool:
            pending = pool.submit(_ground_truth_files, tmp, scene, meshes, storage, labels) if beside else None
            gt_s = _ground_truth_files(tmp, scene, meshes, storage, labels) if ground_truth == "before" else None
            t_render = time.perf_counter()
            images = backend.render(scene, meshes, seed=render_seed)
            t2 = time.perf_counter()
            gt_s = pending.result() if beside else gt_s
        t3 = time.perf_counter()
        backend_timings = dict(backend.timings)
        views, developed = develop(scene, images, render_seed, meshes=meshes)
        _write_views(tmp, views, images if exr else None, storage)
        t_relit = time.perf_counter()
        lighting = []
        for k, variant in enumerate(relit, start=1):  # same meshes, same ground truth, other lights
            seed_k = (int(render_seed) + 7919 * k) % 2**31
            more = backend.render(variant, meshes, seed=seed_k)
            one_metering = (variant.info.get("camera") or {}).get("meter") == "scene"
            views_k, developed_k = develop(variant, more, seed_k, metered=developed if one_metering else None, meshes=meshes)
            _write_views(sample_format.illumination_dir(tmp, k), views_k, more if exr else None, storage)
            lighting.append({"illumination": k, "render_seed": seed_k, **developed_k, **_lighting(variant)})
        if relit:
            lighting.insert(0, {"illumination": 0, "render_seed": int(render_seed), **developed, **_lighting(scene)})
            write_json(tmp / sample_format.ILLUMINATIONS_JSON, lighting)
        sample_format.write(tmp, "calib", scene.rig.calib())
        atomic_write_text(tmp / sample_format.BY_KEY["scene"].name, portable_scene_json(scene, final) + "\n")
        wait = t3 - t2 if beside else t_render - t1  # what the ground truth (and its files) added to the sample
        timings = {"meshes_s": t1 - t0, "ground_truth_s": gt_s, "ground_truth_wait_s": wait, "backend_s": t2 - t_render, **backend_timings}
        if relit:
            timings["illuminations_s"] = time.perf_counter() - t_relit
        timings["write_s"] = time.perf_counter() - t3 - timings.get("illuminations_s", 0.0)
        sample_format.write(
            tmp,
            "meta",
            {
                **meta,
                "materials": materials_meta(scene),
                **developed,
                "render_seed": int(render_seed),
                "renderer": backend.info(),
                "versions": versions(),
                **({"plugins": made_by} if (made_by := plugin_packages(scene)) else {}),
                "timings": timings,
                **({"illuminations": 1 + len(relit)} if relit else {}),
                "storage": storage,
                "labels": [x for x in sample_format.OPTIONAL_LABELS if x in labels],
            },
        )
        if final.exists():  # --overwrite: swap in the new folder, then drop the old one
            old = final.with_name(f"{OLD}{final.name}-{socket.gethostname()}-{os.getpid()}")
            os.rename(final, old)
            os.rename(tmp, final)
            shutil.rmtree(old)
        else:
            os.rename(tmp, final)
        return timings
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
