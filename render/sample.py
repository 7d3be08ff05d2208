"""One dataset sample: ground truth + images of a scene, written as a folder that appears only when complete."""

from __future__ import annotations

import os
import platform
import shutil
import socket
import time
from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.fileio import atomic_write_text, write_exr
from clearstereo.groundtruth import GroundTruth, compute_ground_truth
from clearstereo.groundtruth.compute import material_table, material_template
from clearstereo.materials.textures import linear_to_srgb
from clearstereo.scenes.scene import Scene


def versions() -> dict:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for pkg in ("clearstereo", "numpy", "embreex", "mitsuba", "drjit", "openexr", "pillow"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


AUTO_EXPOSURE_PERCENTILE, AUTO_EXPOSURE_TARGET, AUTO_EXPOSURE_RANGE = 99.0, 0.9, (0.02, 16.0)


def exposure_of(scene: Scene, left: np.ndarray) -> float:
    """The scale applied to both linear views before the sRGB encoding (scene.info['exposure'], default 1)."""
    setting = scene.info.get("exposure", 1.0)
    if setting != "auto":
        return float(setting)
    # the brightest channel, not luminance: warm lamps and sunlit patches clip in red long before luminance does
    p = float(np.percentile(left[..., :3].max(axis=-1), AUTO_EXPOSURE_PERCENTILE))
    return float(np.clip(AUTO_EXPOSURE_TARGET / max(p, 1e-6), *AUTO_EXPOSURE_RANGE))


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
    for path, set_path in portable.user_files():
        set_path(os.path.relpath(_asset(Path(path), root), folder))
    return portable.to_json()


def _asset(src: Path, root: Path) -> Path:
    import hashlib

    data = src.read_bytes()
    dst = root / ASSETS / f"{hashlib.sha256(data).hexdigest()[:16]}-{src.name}"
    if not dst.exists():  # content-addressed: shards writing the same file at once write the same bytes
        dst.parent.mkdir(parents=True, exist_ok=True)
        tmp = dst.with_name(f".{dst.name}.tmp{os.getpid()}")
        tmp.write_bytes(data)
        os.replace(tmp, dst)
    return dst


def materials_meta(scene: Scene) -> dict:
    """{id: {key, template, class}} for the ids of material_left.png."""
    from clearstereo.materials.spec import material_class

    return {
        str(i + 1): {"key": k, "template": material_template(k), "class": material_class(scene.materials[k])}
        for i, k in enumerate(material_table(scene))
    }


def write_ground_truth(folder: Path, gt: GroundTruth) -> None:
    for f in sample_format.FILES:
        if f.key == "disp_left_layers":
            sample_format.write(folder, f.key, (gt.layers_disp, gt.layers_class, gt.layers_instance))
        elif f.ground_truth:
            sample_format.write(folder, f.key, getattr(gt, f.key))


def render_sample(final: Path, scene: Scene, backend, render_seed: int, meta: dict, exr: bool = False) -> dict:
    """Render `scene` into the folder `final` atomically (temp folder, then rename). Returns the timings."""
    final = Path(final)
    tmp = final.with_name(f".tmp-{final.name}-{socket.gethostname()}-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    try:
        t0 = time.perf_counter()
        meshes = scene.world_meshes()
        t1 = time.perf_counter()
        gt = compute_ground_truth(scene, meshes)
        t2 = time.perf_counter()
        images = backend.render(scene, meshes, seed=render_seed)
        t3 = time.perf_counter()
        exposure = exposure_of(scene, images["left"])
        for view in ("left", "right"):
            sample_format.write(tmp, view, to_srgb8(images[view] * exposure))
        if exr:
            for view in ("left", "right"):
                write_exr(tmp / f"{view}.exr", {c: images[view][..., k] for k, c in enumerate("RGB")})
        write_ground_truth(tmp, gt)
        sample_format.write(tmp, "calib", scene.rig.calib())
        atomic_write_text(tmp / sample_format.BY_KEY["scene"].name, portable_scene_json(scene, final) + "\n")
        timings = {"meshes_s": t1 - t0, "ground_truth_s": t2 - t1, "backend_s": t3 - t2, **backend.timings}
        timings["write_s"] = time.perf_counter() - t3
        sample_format.write(
            tmp,
            "meta",
            {
                **meta,
                "materials": materials_meta(scene),
                "exposure": exposure,
                "render_seed": int(render_seed),
                "renderer": backend.info(),
                "versions": versions(),
                "timings": timings,
            },
        )
        if final.exists():  # --overwrite: swap in the new folder, then drop the old one
            old = final.with_name(f".old-{final.name}-{os.getpid()}")
            os.rename(final, old)
            os.rename(tmp, final)
            shutil.rmtree(old)
        else:
            os.rename(tmp, final)
        return timings
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
