"""Dataset generation: config, manifest, resumable and shardable rendering of many samples.

Layout: <out>/manifest.json and <out>/scenes/<index:06d>/ (see clearstereo.sample_format).
Sample i is a pure function of (config, seed, i), so shards, resumes and single re-renders all agree.
"""

from __future__ import annotations

import collections
import logging
import os
import re
import shutil
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from clearstereo.errors import UserError
from clearstereo.fileio import read_json, write_json
from clearstereo.render.sample import render_sample
from clearstereo.sample_format import SAMPLE_FILES, sample_dir, sample_folders
from clearstereo.scenes.config import SceneConfig, preset
from clearstereo.scenes.layouts import sample_seed, scene_rand
from clearstereo.schema import SchemaError, apply_overrides, from_dict, read_mapping, to_dict

log = logging.getLogger("clearstereo.render")
MANIFEST_VERSION = 1


class DatasetError(UserError, ValueError):
    """A user error about the output directory, shard spec or an existing dataset."""


@dataclass
class DatasetConfig:
    preset: str = "tabletop"
    num_scenes: int = 8
    seed: int = 0
    backend: Literal["mitsuba", "blender"] = "mitsuba"
    spp: int = 64
    max_depth: int = 32  # light-path bounces; glass needs many
    exr: bool = False  # also write linear left.exr/right.exr
    # Backend-specific options; None = not given (the backend's default). Giving one the backend does not take
    # is an error (see render.backends), so what the manifest records is what was applied.
    variant: str | None = None  # Mitsuba variant; default: best available
    device: Literal["cpu", "cuda", "optix"] | None = None  # Blender: Cycles device (Mitsuba picks cuda by variant)
    denoise: bool | None = None  # Blender: OIDN denoising
    adaptive: bool | None = None  # Blender: adaptive sampling
    threads: int | None = None  # Blender: fixed CPU thread count
    scene: SceneConfig = field(default_factory=SceneConfig)

    def __post_init__(self):
        if self.num_scenes < 0:
            raise ValueError("num_scenes: expected >= 0")
        if self.spp < 1 or self.max_depth < 1:
            raise ValueError("spp/max_depth: expected >= 1")


def load_config(preset_name: str | None = None, config_file: str | None = None, sets: list[str] = (), **flags) -> DatasetConfig:
    """Preset < config file < --set KEY=VALUE < explicit flags (None flags are ignored)."""
    data: dict = read_mapping(config_file) if config_file else {}
    name = preset_name or data.get("preset", "tabletop")
    try:
        base = preset(name)
    except KeyError:
        raise SchemaError(f"--preset: unknown preset {name!r} (available: tabletop, flying, tiny)") from None
    data = {**data, "preset": name, "scene": _merge(base, data.get("scene", {}))}
    apply_overrides(data, list(sets))
    for key, value in flags.items():
        if value is None:
            continue
        if key in ("width", "height"):
            data["scene"][key] = value
        else:
            data[key] = value
    return from_dict(DatasetConfig, data, config_file or "config")


# Weight tables are replaced, not merged: `families: {glassware: 1}` means glassware only.
_WEIGHT_TABLES = {"families", "glass", "clutter", "mirror", "background"}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        nested = isinstance(v, dict) and isinstance(out.get(k), dict) and k not in _WEIGHT_TABLES
        out[k] = _merge(out[k], v) if nested else v
    return out


def parse_shard(spec: str | None, env=os.environ) -> tuple[int, int]:
    """'I/N' -> (I, N); without a spec, SLURM job arrays give it; else (0, 1)."""
    if spec is None:
        if "SLURM_ARRAY_TASK_ID" in env and "SLURM_ARRAY_TASK_COUNT" in env:
            task, lo = int(env["SLURM_ARRAY_TASK_ID"]), int(env.get("SLURM_ARRAY_TASK_MIN", 0))
            return task - lo, int(env["SLURM_ARRAY_TASK_COUNT"])
        return 0, 1
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", spec)
    if not m or int(m.group(2)) < 1 or int(m.group(1)) >= int(m.group(2)):
        raise DatasetError(f"--shard {spec!r}: expected I/N with 0 <= I < N (e.g. 0/4)")
    return int(m.group(1)), int(m.group(2))


def is_complete(folder: Path) -> bool:
    return all((folder / f).is_file() for f in SAMPLE_FILES)


def _manifest_base(cfg: DatasetConfig) -> dict:
    from clearstereo.render.sample import versions

    return {
        "manifest_version": MANIFEST_VERSION,
        "generator": "clearstereo",
        "generator_version": versions()["clearstereo"],
        "num_scenes": cfg.num_scenes,
        "config": to_dict(cfg),
    }


def _prepare_out(out: Path, cfg: DatasetConfig, overwrite: bool) -> None:
    try:
        (out / "scenes").mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise DatasetError(f"--out {str(out)!r}: cannot write there ({e.strerror})") from None
    manifest = out / "manifest.json"
    if manifest.exists() and not overwrite:
        try:
            old = read_json(manifest)
        except ValueError as e:
            raise DatasetError(str(e)) from None
        if old.get("config") != to_dict(cfg):
            raise DatasetError(
                f"{manifest}: this folder holds a dataset made with another config; "
                "use the same options to resume, --overwrite to replace it, or another --out"
            )
    if not manifest.exists() or overwrite:
        write_json(manifest, _manifest_base(cfg))


def _clean_temp(out: Path, indices: list[int]) -> None:
    """Leftovers of a killed run, for this shard's indices only (other shards may be writing theirs)."""
    mine = {f"{i:06d}" for i in indices}
    for p in (out / "scenes").glob(".tmp-*"):
        if p.name.split("-")[1] in mine:
            shutil.rmtree(p, ignore_errors=True)


_WORKER: dict = {}


_BACKEND_FIELDS = ("spp", "max_depth", "variant", "device", "denoise", "adaptive", "threads")


def backend_settings(cfg: DatasetConfig) -> dict:
    """The backend options this config gives (the unset ones are left to the backend's defaults)."""
    return {k: getattr(cfg, k) for k in _BACKEND_FIELDS if getattr(cfg, k) is not None}


def _backend(cfg: DatasetConfig):
    from clearstereo.render.backends import make_backend

    options = backend_settings(cfg)
    key = (cfg.backend, tuple(options.items()))
    if _WORKER.get("key") != key:
        _WORKER["backend"] = make_backend(cfg.backend, **options)
        _WORKER["key"] = key
    return _WORKER["backend"]


def render_index(out: Path, cfg: DatasetConfig, index: int, library: dict | None = None) -> dict:
    seed = sample_seed(cfg.seed, index)
    scene = scene_rand(seed, cfg.scene, library)
    render_seed = int(seed.generate_state(1)[0])
    meta = {"index": index, "dataset_seed": cfg.seed, "seed_entropy": [cfg.seed, index], "preset": cfg.preset, "spp": cfg.spp}
    return render_sample(sample_dir(out, index), scene, _backend(cfg), render_seed, meta, exr=cfg.exr)


def _worker_render(args) -> tuple[int, dict]:
    from clearstereo.materials.library import load_library

    out, cfg, index = args
    key = ("library", tuple(cfg.scene.materials.library))
    if key not in _WORKER:  # read the YAML templates once per worker process, not once per sample
        _WORKER[key] = load_library(cfg.scene.materials.library)
    return index, render_index(Path(out), cfg, index, _WORKER[key])


def generate(
    out: str | Path, cfg: DatasetConfig, shard: tuple[int, int] = (0, 1), workers: int = 1, overwrite: bool = False, progress: bool = True
) -> dict:
    """Render this shard's missing samples. Returns a summary with counts and timings."""
    from tqdm import tqdm

    from clearstereo.materials.library import load_library
    from clearstereo.render.backends import backend_options

    out = Path(out)
    backend_options(cfg.backend, **backend_settings(cfg))  # an option the backend does not take fails here, before any write
    library = load_library(cfg.scene.materials.library)  # validates user YAML before any work
    _prepare_out(out, cfg, overwrite)
    mine = list(range(shard[0], cfg.num_scenes, shard[1]))
    _clean_temp(out, mine)
    todo = [i for i in mine if overwrite or not is_complete(sample_dir(out, i))]
    log.info("%d samples in shard %d/%d, %d already done, %d to render", len(mine), *shard, len(mine) - len(todo), len(todo))
    timings = []
    bar = tqdm(total=len(todo), desc=f"render {out.name}", unit="pair", disable=not progress or not todo)
    if workers <= 1:
        for i in todo:
            timings.append(render_index(out, cfg, i, library))
            bar.update()
    else:
        import multiprocessing as mp

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
            for _, t in pool.map(_worker_render, [(str(out), cfg, i) for i in todo]):
                timings.append(t)
                bar.update()
    bar.close()
    summary = update_manifest(out)
    summary["rendered"] = len(todo)
    if timings:
        summary["mean_timings_s"] = {k: sum(t.get(k, 0.0) for t in timings) / len(timings) for k in timings[0]}
    return summary


def update_manifest(out: Path) -> dict:
    """Recount what is on disk: samples present and the material/object mixes."""
    out = Path(out)
    manifest = read_json(out / "manifest.json")
    families, templates, classes = collections.Counter(), collections.Counter(), collections.Counter()
    present = []
    from clearstereo.materials.spec import Material, material_class

    for folder in sample_folders(out):
        if not is_complete(folder):
            continue
        present.append(int(folder.name))
        scene = read_json(folder / "scene.json")
        for obj in scene["objects"]:
            families[obj["family"]] += 1
            templates[obj["material"].split("_", 1)[-1]] += 1
            m = from_dict(Material, scene["materials"][obj["material"]], "material")
            classes[str(material_class(m))] += 1
    manifest.update(
        {
            "samples_present": len(present),
            "object_families": dict(sorted(families.items())),
            "material_templates": dict(sorted(templates.items())),
            "material_classes": dict(sorted(classes.items())),
        }
    )
    write_json(out / "manifest.json", manifest)
    return {"present": len(present), "expected": manifest["num_scenes"]}
