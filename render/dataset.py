"""Dataset generation: config, manifest, resumable and shardable rendering of many samples.

Layout: <out>/manifest.json and <out>/scenes/<index:06d>/ (see clearstereo.sample_format).
Sample i is a pure function of (config, seed, i), so shards, resumes and single re-renders all agree.
"""

from __future__ import annotations

import collections
import contextlib
import errno
import logging
import os
import re
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from clearstereo.errors import UserError
from clearstereo.fileio import atomic_write, check_writable_dir, read_json, write_json
from clearstereo.render.backends import mitsuba_refusal
from clearstereo.render.sample import ASSETS, render_sample
from clearstereo.sample_format import sample_dir, sample_folders
from clearstereo.scenes.config import PRESETS, MaterialConfig, SceneConfig, preset
from clearstereo.scenes.illumination import relight
from clearstereo.scenes.layouts import sample_seed, scene_rand
from clearstereo.schema import SchemaError, from_dict, layered_config, read_mapping, resolve_path, to_dict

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
    spp: int | None = None  # samples per pixel; None: the preset's (room: 16, denoised), else DEFAULT_SPP
    max_depth: int = 32  # light-path bounces; glass needs many
    exr: bool = False  # also write linear left.exr/right.exr
    # Backend-specific options; None = not given (the backend's default). Giving one the backend does not take
    # is an error (see render.backends), so what the manifest records is what was applied.
    variant: str | None = None  # Mitsuba variant; default: best available
    rr_depth: int | None = None  # Mitsuba: Russian roulette from this path depth (default 5)
    device: Literal["cpu", "cuda", "optix"] | None = None  # Blender: Cycles device (Mitsuba picks cuda by variant)
    denoise: bool | None = None  # OIDN on both views (both backends); None: the preset's default (room: on)
    adaptive: bool | None = None  # Blender: adaptive sampling
    threads: int | None = None  # Blender: fixed CPU thread count
    # Lighting set-ups per scene (scenes.illumination): the same geometry and cameras, ground truth computed once
    illuminations: int = 1
    scene: SceneConfig = field(default_factory=SceneConfig)

    def __post_init__(self):
        if self.num_scenes < 0:
            raise ValueError("num_scenes: expected >= 0")
        if self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed}")
        for name in ("rr_depth", "threads"):
            if getattr(self, name) is not None and getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        if (self.spp is not None and self.spp < 1) or self.max_depth < 1:
            raise ValueError("spp/max_depth: expected >= 1")
        if not 1 <= self.illuminations <= 64:
            raise ValueError(f"illuminations: expected 1..64, got {self.illuminations}")


# Flags of `clearstereo render` and the config field each one sets.
FLAG_FIELDS = {
    "num_scenes": "num_scenes",
    "seed": "seed",
    "backend": "backend",
    "spp": "spp",
    "width": "scene.width",
    "height": "scene.height",
    "variant": "variant",
    "rr_depth": "rr_depth",
    "exr": "exr",
    "device": "device",
    "denoise": "denoise",
    "adaptive": "adaptive",
    "threads": "threads",
    "illuminations": "illuminations",
}


def load_config(preset_name: str | None = None, config_file: str | None = None, sets: list[str] = (), **flags) -> DatasetConfig:
    """Preset < config file < --set KEY=VALUE < explicit flags (None flags are ignored). A flag and a --set that
    give one field different values are refused. Paths in the file resolve against the file's folder.
    Each layer is checked on its own, so an error names where the bad value came from."""
    data: dict = read_mapping(config_file) if config_file else {}
    if config_file:
        _resolve_file_paths(data, Path(config_file).resolve().parent)
    name = preset_name or data.get("preset", "tabletop")
    try:
        base = preset(name)
    except KeyError:
        raise SchemaError(f"--preset: unknown preset {name!r} (available: {', '.join(PRESETS)})") from None
    if not isinstance(data.get("scene", {}), dict):
        raise SchemaError(f"{config_file}: scene: expected a mapping")
    data = {**data, "preset": name, "scene": _merge(base, data.get("scene", {}))}
    fields = {FLAG_FIELDS[k]: (f"--{k.replace('_', '-')}", v) for k, v in flags.items()}
    return layered_config(DatasetConfig, data, config_file or f"--preset {name}", list(sets), fields, "scene.camera.baseline=[0.05,0.1]")


def _resolve_file_paths(data: dict, base: Path) -> None:
    scene = data.get("scene")
    if not isinstance(scene, dict):
        return
    objects, materials, lights, world = (scene.get(k) for k in ("objects", "materials", "lights", "world"))
    for section, key in (
        (objects, "mesh_dir"),
        (objects, "asset_dir"),
        (materials, "texture_dir"),
        (lights, "environment_dir"),
        (world, "blend"),
    ):
        if isinstance(section, dict) and isinstance(section.get(key), str):
            section[key] = resolve_path(section[key], base)
    if isinstance(materials, dict) and isinstance(materials.get("library"), list):
        materials["library"] = [resolve_path(p, base) if isinstance(p, str) else p for p in materials["library"]]


# Weight tables are replaced, not merged: `families: {glassware: 1}` means glassware only.
_WEIGHT_TABLES = {"families", *MaterialConfig.ROLES}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        nested = isinstance(v, dict) and isinstance(out.get(k), dict) and k not in _WEIGHT_TABLES
        out[k] = _merge(out[k], v) if nested else v
    return out


def parse_shard(spec: str | None, env=os.environ) -> tuple[int, int]:
    """'I/N' -> (I, N); without a spec, a SLURM job array gives it (any step and offset); else (0, 1)."""
    if spec is None:
        if "SLURM_ARRAY_TASK_ID" in env:
            return _slurm_shard(env)
        return 0, 1
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", spec)
    if not m or int(m.group(2)) < 1 or int(m.group(1)) >= int(m.group(2)):
        raise DatasetError(f"--shard {spec!r}: expected I/N with 0 <= I < N (e.g. 0/4)")
    return int(m.group(1)), int(m.group(2))


def _slurm_shard(env) -> tuple[int, int]:
    """Task ids lo, lo+step, ..., hi map to shards 0..count-1; anything else is refused rather than guessed."""
    try:
        task = int(env["SLURM_ARRAY_TASK_ID"])
        lo, step = int(env.get("SLURM_ARRAY_TASK_MIN", 0)), int(env.get("SLURM_ARRAY_TASK_STEP", 1))
        if "SLURM_ARRAY_TASK_COUNT" not in env and "SLURM_ARRAY_TASK_MAX" not in env:
            raise DatasetError("SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_COUNT or _MAX: pass --shard I/N")
        count = int(env.get("SLURM_ARRAY_TASK_COUNT", 0)) or (int(env["SLURM_ARRAY_TASK_MAX"]) - lo) // max(step, 1) + 1
        hi = int(env.get("SLURM_ARRAY_TASK_MAX", lo + (count - 1) * step))
    except ValueError:
        raise DatasetError("SLURM_ARRAY_TASK_*: expected integers; pass --shard I/N instead") from None
    if step < 1 or (hi - lo) % step or count != (hi - lo) // step + 1:
        raise DatasetError(
            f"SLURM array {lo}-{hi}:{step} with {count} tasks is not an even range (a list of ids?): pass --shard I/N "
            "explicitly for each task"
        )
    if task < lo or task > hi or (task - lo) % step:
        raise DatasetError(f"SLURM_ARRAY_TASK_ID {task}: not a task of the array {lo}-{hi}:{step}")
    return (task - lo) // step, count


def is_complete(folder: Path) -> bool:
    """Done means readable and whole, not merely present: a corrupt sample is rendered again."""
    from clearstereo.render.check import quick_problems

    return not quick_problems(folder)


def _comparable(config: dict) -> dict:
    """A dataset may grow: sample i depends only on (config, seed, i), so the count is not part of its identity.
    The variant and device are compared as used (the renderer record), not as written: pinning the variant
    that the automatic choice took continues the dataset. spp is compared as applied (a preset's default or
    the one given: a dataset written when 64 was every preset's default resumes at 64)."""
    out = {k: v for k, v in config.items() if k not in ("num_scenes", "variant", "device")}
    if out.get("spp") is None:
        out["spp"] = PRESET_BACKEND_DEFAULTS.get((config.get("preset"), config.get("backend")), {}).get("spp", DEFAULT_SPP)
    return out


@contextlib.contextmanager
def manifest_lock(out: Path):
    """Serialises read-modify-write of manifest.json between shards that finish together."""
    import fcntl

    with open(out / ".manifest.lock", "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def read_manifest(out: Path) -> dict | None:
    path = out / "manifest.json"
    if not path.exists():
        return None
    try:
        manifest = read_json(path)
    except ValueError as e:
        raise DatasetError(f"{e}; repair or remove it, or use --overwrite") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("config"), dict):
        raise DatasetError(f"{path}: not a clearstereo manifest (no config); use --overwrite or another --out")
    return manifest


def _check_compatible(manifest: dict, cfg: DatasetConfig, renderer: dict, out: Path) -> None:
    if _comparable(manifest["config"]) != _comparable(to_dict(cfg)):
        old, new = _comparable(manifest["config"]), _comparable(to_dict(cfg))
        diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        raise DatasetError(
            f"{out / 'manifest.json'}: this folder holds a dataset made with another config (differs in: "
            f"{', '.join(diff)}); use the same options to resume or grow it, --overwrite to replace it, or another --out"
        )
    old = manifest.get("renderer")
    keys = ("backend", "variant", "device")
    if old and any(old.get(k) != renderer.get(k) for k in keys):
        fmt = lambda r: " ".join(str(r.get(k)) for k in keys if r.get(k) is not None)  # noqa: E731
        raise DatasetError(
            f"{out}: its samples were rendered with {fmt(old)}, this run would use {fmt(renderer)}: images would "
            "mix; make the same renderer available (e.g. apt-get install libllvm19 for llvm_ad_rgb) or use another --out"
        )


def _new_manifest(cfg: DatasetConfig, renderer: dict, old: dict | None) -> dict:
    from clearstereo.render.sample import versions

    num = max(cfg.num_scenes, int(old.get("num_scenes", 0)) if old else 0)
    manifest = dict(old or {})
    manifest.update(
        {
            "manifest_version": MANIFEST_VERSION,
            "generator": "clearstereo",
            "generator_version": versions()["clearstereo"],
            "num_scenes": num,
            "config": {**to_dict(cfg), "num_scenes": num},
            "renderer": (old or {}).get("renderer") or renderer,
        }
    )
    return manifest


def _clean_temp(out: Path, indices: list[int]) -> None:
    """Leftovers of a killed run, for this shard's indices only (other shards may be writing theirs)."""
    mine = {f"{i:06d}" for i in indices}
    for p in (out / "scenes").glob(".tmp-*"):
        if p.name.split("-")[1] in mine:
            shutil.rmtree(p, ignore_errors=True)


_WORKER: dict = {}


_BACKEND_FIELDS = ("spp", "max_depth", "variant", "rr_depth", "device", "denoise", "adaptive", "threads")


# Defaults a preset brings to a backend, where the config leaves the option unset. A closed room keeps light
# bouncing: Russian roulette from the second bounce renders it about 2x faster, unbiased, with a little more
# noise (bench/render_bench.py --preset room --rr-depth 5 2). Rooms (ours and a user's .blend) are denoised (clean images, as a camera's)
# where the denoiser is installed: Cycles has its own, Mitsuba needs the `denoise` extra (pyoidn).
# Denoised, 16 spp is cleaner than 64 raw (README, "Clean images") at a quarter of the time.
DEFAULT_SPP = 64
PRESET_BACKEND_DEFAULTS = {
    ("room", "mitsuba"): {"spp": 16, "rr_depth": 2, "denoise": "if installed"},
    ("room", "blender"): {"spp": 16, "denoise": True},
    ("blend", "mitsuba"): {"spp": 16, "rr_depth": 2, "denoise": "if installed"},
    ("blend", "blender"): {"spp": 16, "denoise": True},
}


def backend_settings(cfg: DatasetConfig) -> dict:
    """The backend options this config gives; unset ones take the preset's default, else the backend's."""
    import importlib.util

    given = {k: getattr(cfg, k) for k in _BACKEND_FIELDS if getattr(cfg, k) is not None}
    out = {"spp": DEFAULT_SPP, **PRESET_BACKEND_DEFAULTS.get((cfg.preset, cfg.backend), {}), **given}
    if out.get("denoise") == "if installed":
        out["denoise"] = importlib.util.find_spec("pyoidn") is not None
    return out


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
    meta = {
        "index": index,
        "dataset_seed": cfg.seed,
        "seed_entropy": [cfg.seed, index],
        "preset": cfg.preset,
        "spp": backend_settings(cfg)["spp"],
    }
    relit = [relight(scene, seed, k, cfg.scene) for k in range(1, cfg.illuminations)]
    return render_sample(sample_dir(out, index), scene, _backend(cfg), render_seed, meta, exr=cfg.exr, relit=relit)


def _worker_render(args) -> tuple[int, dict]:
    from clearstereo.materials.library import load_library

    out, cfg, index = args
    key = ("library", tuple(cfg.scene.materials.library))
    if key not in _WORKER:  # read the YAML templates once per worker process, not once per sample
        _WORKER[key] = load_library(cfg.scene.materials.library)
    return index, render_index(Path(out), cfg, index, _WORKER[key])


def _die_with_parent(parent: int) -> None:
    """Worker initializer: a worker must not outlive `render` (killed with -9, its queue would go on)."""
    import ctypes
    import signal
    import threading
    import time

    logging.getLogger("clearstereo").setLevel(logging.ERROR)  # the parent already said what the workers would repeat
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the watchdog below still ends it
        pass

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _disk_full(e: OSError) -> bool:
    return e.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


BYTES_PER_PIXEL = 600  # a room sample peaks at about 380 B per pixel (Mitsuba llvm, 960x540 -> 1920x1080); denoising guides add more


def check_memory(cfg: DatasetConfig) -> None:
    """Refuse an image size whose sample cannot fit in this machine's memory, before anything is written."""
    w, h = cfg.scene.width, cfg.scene.height
    need = w * h * BYTES_PER_PIXEL
    have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > have:
        raise DatasetError(
            f"--width {w} --height {h}: one sample needs about {need / 2**30:.0f} GiB, this machine has {have / 2**30:.0f} GiB"
        )


DATASET_ENTRIES = {"manifest.json", ".manifest.lock", "scenes", ASSETS}  # what a dataset folder holds at its top


USER_FOLDERS = ("materials.texture_dir", "lights.environment_dir", "objects.mesh_dir", "objects.asset_dir")  # scene fields naming a folder
USER_FILES = ("world.blend",)  # scene fields naming a file


def _folder_fields(cfg: DatasetConfig, fields=USER_FOLDERS):
    for field_name in fields:
        group, name = field_name.split(".")
        yield field_name, getattr(cfg.scene, group), name


def _file_fields(cfg: DatasetConfig):
    return _folder_fields(cfg, USER_FILES)


def mirror_user_folders(out: Path, cfg: DatasetConfig) -> None:
    """Copies (hard links where the disk allows) of every file in the config's user folders, and of its user
    files (a .blend world), under DIR/assets/folders/<field>/, same relative paths: a moved dataset still draws new samples and re-renders
    broken ones with the same picks when the original folders are gone."""
    for field_name, group, name in _folder_fields(cfg):
        src = getattr(group, name)
        if not src or not Path(src).is_dir() or Path(src).resolve() == (out / ASSETS / "folders" / field_name).resolve():
            continue
        for f in sorted(q for q in Path(src).rglob("*") if q.is_file()):
            _mirror(f, out / ASSETS / "folders" / field_name / f.relative_to(src))
    for field_name, group, name in _file_fields(cfg):
        src = getattr(group, name)
        if src and Path(src).is_file() and Path(src).resolve().parent != (out / ASSETS / "folders" / field_name).resolve():
            dst = out / ASSETS / "folders" / field_name / Path(src).name
            if not dst.exists():  # a .blend with its images packed in: it renders without the user's folders
                from clearstereo.scenes.blendfile import packed_copy

                dst.parent.mkdir(parents=True, exist_ok=True)
                packed_copy(src, dst)


def _mirror(f: Path, dst: Path) -> None:
    if dst.exists() and dst.stat().st_size == f.stat().st_size:
        return
    dst.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(dst, lambda tmp: _link_or_copy(f, tmp))


def _link_or_copy(src: Path, dst: Path) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def with_dataset_folders(out: Path, cfg: DatasetConfig) -> DatasetConfig:
    """The config with each user folder or file that no longer exists replaced by the dataset's own copy of it."""
    import copy

    cfg = copy.deepcopy(cfg)
    for field_name, group, name in _folder_fields(cfg):
        src, mirror = getattr(group, name), out / ASSETS / "folders" / field_name
        if src and not Path(src).is_dir() and mirror.is_dir():
            log.info("scene.%s: %s is gone; using the dataset's copy in %s", field_name, src, mirror)
            setattr(group, name, str(mirror))
    for field_name, group, name in _file_fields(cfg):
        src = getattr(group, name)
        mirror = out / ASSETS / "folders" / field_name / Path(src or "-").name
        if src and not Path(src).is_file() and mirror.is_file():
            log.info("scene.%s: %s is gone; using the dataset's copy %s", field_name, src, mirror)
            setattr(group, name, str(mirror))
    return cfg


def prepare(out: Path, cfg: DatasetConfig, overwrite: bool = False):
    """Validate everything before anything is written: the output folder, the templates and the files the
    config refers to, the backend with its variant and device; then an existing dataset's compatibility.
    Returns (material library, backend)."""
    from clearstereo.materials.library import load_library
    from clearstereo.scenes.layouts import validate

    out = Path(out)
    check_memory(cfg)
    check_writable_dir(out, "--out")
    foreign = (
        sorted(p.name for p in out.iterdir() if p.name not in DATASET_ENTRIES and not p.name.startswith(".manifest"))
        if out.is_dir()
        else []
    )
    if foreign and not overwrite:
        raise DatasetError(
            f"--out {str(out)!r}: holds files that are not a clearstereo dataset ({', '.join(foreign[:3])}"
            f"{', ...' if len(foreign) > 3 else ''}): give a new or empty folder or a dataset to continue, or --overwrite "
            "(which replaces only the dataset's own files)"
        )
    library = load_library(cfg.scene.materials.library)
    effective = with_dataset_folders(out, cfg)
    validate(effective.scene, library)
    if effective.scene.layout == "blend" and cfg.backend == "mitsuba":
        from clearstereo.scenes.blendroom import mitsuba_refusals

        refused = mitsuba_refusals(effective.scene, library)
        if refused:
            raise SchemaError(mitsuba_refusal(Path(effective.scene.world.blend).name, refused))
    backend = _backend(cfg)  # builds it: a missing renderer, variant or GPU fails here
    manifest = None if overwrite else read_manifest(out)
    if manifest is not None:
        _check_compatible(manifest, cfg, backend.info(), out)
    return library, backend, manifest, effective


def generate(
    out: str | Path, cfg: DatasetConfig, shard: tuple[int, int] = (0, 1), workers: int = 1, overwrite: bool = False, progress: bool = True
) -> dict:
    """Render this shard's missing or broken samples. Returns a summary with counts and timings."""
    from tqdm import tqdm

    out = Path(out)
    t_start = time.perf_counter()
    library, backend, manifest, effective = prepare(out, cfg, overwrite)
    try:
        (out / "scenes").mkdir(parents=True, exist_ok=True)
        with manifest_lock(out):
            current = None if overwrite else read_manifest(out)
            write_json(out / "manifest.json", _new_manifest(cfg, backend.info(), current))
        mirror_user_folders(out, cfg)
    except OSError as e:
        raise DatasetError(f"--out {str(out)!r}: cannot write there ({e.strerror})") from None
    mine = list(range(shard[0], cfg.num_scenes, shard[1]))
    _clean_temp(out, mine)
    todo = [i for i in mine if overwrite or not is_complete(sample_dir(out, i))]
    log.info("%d samples in shard %d/%d, %d already done, %d to render", len(mine), *shard, len(mine) - len(todo), len(todo))
    timings = []
    bar = tqdm(total=len(todo), desc=f"render {out.name}", unit="pair", disable=not progress or not todo)
    try:
        if workers <= 1:
            for i in todo:
                timings.append(render_index(out, effective, i, library))
                bar.update()
        else:
            import multiprocessing as mp

            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
                for _, t in pool.map(_worker_render, [(str(out), effective, i) for i in todo]):
                    timings.append(t)
                    bar.update()
    except OSError as e:
        if not _disk_full(e):
            raise
        raise DatasetError(
            f"{out}: no space left on the device ({len(timings)} new samples finished; every complete sample is kept "
            "and counted): free space and run the same command to resume"
        ) from None
    finally:
        bar.close()
        try:
            counts = update_manifest(out)
        except OSError as e:
            log.warning("manifest.json not updated (%s); `clearstereo check` recounts the samples", e.strerror)
            counts = {"present": None, "expected": cfg.num_scenes}
    seconds = time.perf_counter() - t_start
    summary = {
        "rendered": len(todo),
        **counts,
        "seconds": round(seconds, 2),
        "pairs_per_min": round(60 * len(todo) / seconds, 2) if todo else 0.0,
        "out": str(out),
    }
    if timings:
        summary["mean_timings_s"] = {k: round(sum(t.get(k, 0.0) for t in timings) / len(timings), 4) for k in timings[0]}
    return summary


def repair(out: str | Path, progress: bool = True) -> dict:
    """Re-render exactly the samples that fail `check` (and the missing ones), from the manifest's config."""
    from tqdm import tqdm

    from clearstereo.render.check import check_dataset

    out = Path(out)
    manifest = read_manifest(out)
    if manifest is None:
        raise DatasetError(f"{out}: no manifest.json (not a clearstereo dataset, or made before it was written)")
    cfg = from_dict(DatasetConfig, manifest["config"], f"{out / 'manifest.json'}: config")
    library, backend, _, effective = prepare(out, cfg)
    bad = check_dataset(out)
    indices = sorted(int(k) for k in bad if k.isdigit())
    present = {int(f.name) for f in sample_folders(out)}
    indices = sorted(set(indices) | (set(range(cfg.num_scenes)) - present))
    for i in tqdm(indices, desc=f"repair {out.name}", unit="pair", disable=not progress or not indices):
        render_index(out, effective, i, library)
    counts = update_manifest(out)
    return {"repaired": indices, **counts}


def update_manifest(out: Path) -> dict:
    """Recount what is on disk (under the lock): good samples present and the material/object mixes."""
    out = Path(out)
    with manifest_lock(out):
        return _recount(out)


def _recount(out: Path) -> dict:
    manifest = read_json(out / "manifest.json")
    families, templates, classes = collections.Counter(), collections.Counter(), collections.Counter()
    present = []
    from clearstereo.materials.spec import Material, material_class
    from clearstereo.scenes.scene import material_template

    for folder in sample_folders(out):
        if not is_complete(folder):
            continue
        present.append(int(folder.name))
        scene = read_json(folder / "scene.json")
        for obj in scene["objects"]:
            families[obj["family"]] += 1
            templates[material_template(obj["material"])] += 1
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
