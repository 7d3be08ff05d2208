"""DIR/manifest.json: what a dataset was made with, under a lock that shards share, and what it holds now.

Layout: DIR/manifest.json and DIR/scenes/<index:06d>/ (see clearstereo.sample_format). Sample i is a pure
function of (config, seed, i), so shards, resumes and single re-renders all agree.
"""

from __future__ import annotations

import collections
import contextlib
import os
import shutil
from pathlib import Path

import numpy as np

from clearstereo.dataset.config import DatasetConfig, DatasetError, comparable_config
from clearstereo.fileio import read_json, write_json
from clearstereo.render.backends import BACKENDS, pinned_options
from clearstereo.sample_format import decode_counted, encode_counted, present_indices, sample_dir, sample_folders
from clearstereo.schema import differences, from_dict, to_dict

MANIFEST_VERSION = 1
# Preset defaults that changed, with the value datasets made before were drawn with: named when resuming one.
CHANGED_DEFAULTS = {
    "scene.materials.texel_width": 1280,  # "auto" since textures follow the render width
    "scene.camera.exposure": "auto",  # the room's: "metered" since images are exposed as a camera meters them
    "scene.camera.meter": "each_setup",
    "scene.camera.sensor.enabled": False,  # the room's sensor is on since
    "scene.camera.sensor.base_exposure": None,
    "scene.camera.sensor.profiles": {},  # the room's camera is a profile (tripod) since
    "scene.lights.key": 0.0,  # the room's dominant light since
    # and each backend's options added since (its options class's BEFORE: Mitsuba's guides' spp, light picks,
    # integrator for media, sampler)
    **{k: v for cls, _ in BACKENDS.values() for k, v in cls.BEFORE.items()},
}


def _as_set(value) -> str:
    """A value as --set reads it (YAML): null, false, 1280, auto."""
    return "null" if value is None else str(value).lower() if isinstance(value, bool) else str(value)


FLAGS = {"spp": "--spp", "seed": "--seed", "backend": "--backend", "scene.width": "--width", "scene.height": "--height"}


def _config_change(old: dict, new: dict) -> str:
    """What differs between a dataset's config and this run's: each field with both values, then what to pass to
    go on with the dataset; another preset is named as such (not its some 70 fields)."""
    import json

    if old.get("preset") != new.get("preset"):
        return f"it was made with --preset {old.get('preset')}, this run uses {new.get('preset')}); pass --preset {old.get('preset')} to go on with it"
    show = lambda v: json.dumps(v, separators=(",", ":")) if isinstance(v, (dict, list)) else _as_set(v)  # noqa: E731
    diff = differences(old, new)
    values = []
    for f in diff:
        was, now = show(_field(old, f)), show(_field(new, f))
        changed = " (a default that has changed since)" if f in CHANGED_DEFAULTS and _field(old, f) == CHANGED_DEFAULTS[f] else ""
        values.append(f"{f}: {was} in the dataset, {now} now{changed}" if len(was) + len(now) < 80 else f"{f}: not the same{changed}")
    order = [f for f in CHANGED_DEFAULTS if f in diff] + [f for f in diff if f not in CHANGED_DEFAULTS]
    args = [f"{FLAGS[f]} {show(_field(old, f))}" if f in FLAGS else f"--set {f}={show(_field(old, f))}" for f in order]
    return f"differs in: {', '.join(diff)}; {'; '.join(values)}); pass {' '.join(args)} to go on with it"


def _field(config: dict, dotted: str):
    for key in dotted.split("."):
        config = config.get(key) if isinstance(config, dict) else None
    return config


def is_complete(folder: Path, manifest: dict | None = None) -> bool:
    """Done means readable and whole, not merely present: a corrupt sample is rendered again. Given the dataset's
    manifest, also this dataset's sample at this index (`provenance_problems`): a copy, or a sample another
    dataset left in the folder, is never counted as done."""
    from clearstereo.dataset.check import complete_sample, provenance_problems

    s = complete_sample(folder)  # meta.json read once, for both questions
    return s is not None and (manifest is None or not provenance_problems(folder, s["meta"], manifest))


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


def _as_now(config: dict) -> dict:
    """A manifest's config with the fields added since it was written at their defaults (which reproduce what
    the older version drew), so a dataset made before a new option still resumes."""
    backend = BACKENDS.get(config.get("backend", "mitsuba"))
    if backend is not None:
        config = {**backend[0].BEFORE, **config}
    try:
        return to_dict(from_dict(DatasetConfig, config, "manifest config"))
    except (ValueError, TypeError):
        return config  # not loadable any more: compared as written, and the difference is named


def check_compatible(manifest: dict, cfg: DatasetConfig, renderer: dict, out: Path) -> None:
    old, new = _as_now(manifest["config"]), to_dict(cfg)
    # spp as applied (a preset's default may change): the first sample's, and this run's
    if old.get("spp") is None and (manifest.get("renderer") or {}).get("spp"):
        old["spp"] = manifest["renderer"]["spp"]
    if new.get("spp") is None and renderer.get("spp"):
        new["spp"] = renderer["spp"]
    old, new = comparable_config(old), comparable_config(new)
    if old != new:
        raise DatasetError(
            f"{out / 'manifest.json'}: this folder holds a dataset made with another config ({_config_change(old, new)}, "
            "or use the same options to resume or grow it, --overwrite to replace it, or another --out"
        )
    old = manifest.get("renderer")
    keys = ("backend", *pinned_options(old.get("backend") if old else None), *pinned_options(renderer.get("backend")))
    keys = tuple(dict.fromkeys(keys))
    if old and any(old.get(k) != renderer.get(k) for k in keys):
        fmt = lambda r: " ".join(str(r.get(k)) for k in keys if r.get(k) is not None)  # noqa: E731
        same_backend = old.get("backend") == renderer.get("backend")
        differ = [k for k in keys[1:] if same_backend and old.get(k) is not None and old.get(k) != renderer.get(k)]
        pin = f"pass {' '.join(f'--{k} {old[k]}' for k in differ)} to go on with it, " if differ else ""
        raise DatasetError(
            f"{out}: its samples were rendered with {fmt(old)}, this run would use {fmt(renderer)}: images would "
            f"mix; {pin}make the same renderer available (e.g. apt-get install libllvm19 for llvm_ad_rgb) or use another --out"
        )


def new_manifest(cfg: DatasetConfig, renderer: dict, old: dict | None) -> dict:
    from clearstereo.dataset.sample import versions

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
    from clearstereo import plugins

    installed = plugins.installed()
    if installed:  # the user packages that may have made its samples (each sample's meta.json: which did)
        manifest["plugins"] = installed
    return empty_counts(manifest) if old is None else manifest


def clean_temp(out: Path, indices: list[int]) -> None:
    """Leftovers of a killed run, for this shard's indices only (other shards may be writing theirs): half-written
    samples are removed; a sample swapped out by --overwrite is removed where its new one is in place, and put
    back where the run was killed between the two renames (it is the last complete one)."""
    from clearstereo.dataset.sample import OLD, leftover

    mine = {f"{i:06d}" for i in indices}
    for p in sorted((out / "scenes").glob(".*")):
        kind, name = leftover(p) or (None, None)
        if name not in mine:
            continue
        if kind == OLD and not (p.parent / name).exists():
            os.rename(p, p.parent / name)
        else:
            shutil.rmtree(p, ignore_errors=True)


def empty_counts(manifest: dict) -> dict:
    """A manifest that counts no sample yet (a new dataset, or one --overwrite replaces)."""
    encode_counted(manifest, np.zeros(0, bool))
    manifest.update({"samples_present": 0, "object_families": {}, "material_templates": {}, "material_classes": {}})
    return manifest


def sample_tally(scene: dict) -> dict[str, collections.Counter]:
    """What one sample adds to the manifest's mixes: its objects' families, material templates and classes."""
    from clearstereo.materials.spec import Material, material_class
    from clearstereo.scenes.description.scene import material_template

    out = {k: collections.Counter() for k in MIXES}
    for obj in scene["objects"]:
        out["object_families"][obj["family"]] += 1
        out["material_templates"][material_template(obj["material"])] += 1
        m = from_dict(Material, scene["materials"][obj["material"]], "material")
        out["material_classes"][str(material_class(m))] += 1
    return out


MIXES = ("object_families", "material_templates", "material_classes")


def add_counts(manifest: dict, tallies: dict[int, dict], present: set[int]) -> dict:
    """Count the samples `tallies` holds ({index: sample_tally}) that the manifest does not count yet; the
    number present is that of counted samples whose folders are in `present`. A sample is a pure function of
    (config, seed, index), so one rendered again adds nothing new: a count never needs the other samples."""
    counted = decode_counted(manifest)
    n = max([int(manifest.get("num_scenes", 0)), *(i + 1 for i in tallies)], default=0)
    counted = np.concatenate([counted, np.zeros(max(0, n - counted.size), bool)])
    mixes = {k: collections.Counter(manifest.get(k) or {}) for k in MIXES}
    for i, tally in sorted(tallies.items()):
        if not counted[i]:
            counted[i] = True
            for k in MIXES:
                mixes[k].update(tally[k])
    manifest.update({k: dict(sorted(mix.items())) for k, mix in mixes.items()})
    encode_counted(manifest, counted)
    manifest["samples_present"] = int(sum(1 for i in present if i < counted.size and counted[i]))
    return manifest


def update_manifest(out: Path, finished: list[int] | None = None, fresh: bool = False) -> dict:
    """Count the samples a run finished (under the lock shards share): only their scene.json is read. `fresh`:
    the counts from scratch, of `finished` alone (every complete sample, as a full check has just found them).
    A manifest that keeps no record of what it counted (written by an older version), or `finished=None`, is
    recounted from every sample on disk."""
    out = Path(out)
    with manifest_lock(out):
        manifest = read_json(out / "manifest.json")
        if finished is None or (decode_counted(manifest) is None and not fresh):
            return _recount(out, manifest)
        if fresh:
            empty_counts(manifest)
        tallies = {}
        for i in finished:
            try:
                tallies[i] = sample_tally(read_json(sample_dir(out, i) / "scene.json"))
            except (OSError, ValueError, KeyError):
                continue  # gone or broken since: not counted (`check` names it)
        add_counts(manifest, tallies, present_indices(out))
        write_json(out / "manifest.json", manifest)
    return {"present": manifest["samples_present"], "expected": manifest["num_scenes"]}


def _recount(out: Path, manifest: dict) -> dict:
    """Every complete sample of this dataset on disk, read again: the counts from scratch."""
    from clearstereo.dataset.check import complete_sample, provenance_problems

    tallies = {}
    for folder in sample_folders(out):
        s = complete_sample(folder)  # its scene.json among its files: the tally from what was read
        if s is not None and not provenance_problems(folder, s["meta"], manifest):
            tallies[int(folder.name)] = sample_tally(s["scene"])
    add_counts(empty_counts(manifest), tallies, set(tallies))
    write_json(out / "manifest.json", manifest)
    return {"present": manifest["samples_present"], "expected": manifest["num_scenes"]}
