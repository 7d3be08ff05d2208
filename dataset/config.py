"""What `clearstereo render` is asked for: the dataset config, its layers (preset < file < --set < flags)
and the backend options it applies."""

from __future__ import annotations

from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Literal

from clearstereo.errors import UserError
from clearstereo.render.backends import BACKENDS, option_fields, option_type, pinned_options, preset_defaults, resolved
from clearstereo.sample_format import OPTIONAL_LABELS, STORAGES
from clearstereo.scenes.description.config import USER_FILES, MaterialConfig, SceneConfig, user_folders
from clearstereo.scenes.description.presets import PRESETS, preset
from clearstereo.schema import SchemaError, layered_config, read_mapping, resolve_path, to_dict


class DatasetError(UserError, ValueError):
    """A user error about the output directory, shard spec or an existing dataset."""


@dataclass
class _DatasetFields:
    preset: str = "tabletop"
    num_scenes: int = 8
    seed: int = 0
    backend: Literal[tuple(BACKENDS)] = "mitsuba"  # the registry's names (render.backends.BACKENDS)
    spp: int | None = None  # samples per pixel; None: the preset's (room: 8 denoised with Mitsuba), else the backend's (64)
    max_depth: int = 32  # light-path bounces; glass needs many
    denoise: bool | None = None  # OIDN on both views (both backends); None: the preset's default (room: on)
    exr: bool = False  # also write linear left.exr/right.exr
    # Lighting set-ups per scene (scenes.samplers.illumination): the same geometry and cameras, ground truth
    # computed once
    illuminations: int = 1
    # How the files are stored (clearstereo.sample_format.STORAGES: standard PFM/ZIP, or compact, the same values
    # in fewer bytes) and which of the optional labels are written (OPTIONAL_LABELS; the others always are)
    storage: Literal[STORAGES] = "standard"
    labels: list[str] = field(default_factory=lambda: list(OPTIONAL_LABELS))
    scene: SceneConfig = field(default_factory=SceneConfig)

    def __post_init__(self):
        if self.num_scenes < 1:
            raise ValueError(f"num_scenes: expected >= 1 sample, got {self.num_scenes}")
        if self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed}")
        for name in BACKEND_OPTIONS:  # every integer option of a backend counts something (depths, samples, threads)
            value = getattr(self, name)
            if isinstance(value, int) and not isinstance(value, bool) and value < 1:
                raise ValueError(f"{name}: expected >= 1, got {value}")
        if self.spp is not None and self.spp < 1:
            raise ValueError(f"spp: expected >= 1 samples per pixel, got {self.spp}")
        if self.max_depth < 1:
            raise ValueError(f"max_depth: expected >= 1 light-path bounces, got {self.max_depth}")
        if not 1 <= self.illuminations <= 64:
            raise ValueError(f"illuminations: expected 1..64, got {self.illuminations}")
        unknown = [x for x in self.labels if x not in OPTIONAL_LABELS]
        if unknown:
            raise ValueError(f"labels: expected a list of some of {', '.join(OPTIONAL_LABELS)}, got {', '.join(map(str, unknown))}")
        self.labels = [x for x in OPTIONAL_LABELS if x in self.labels]  # one order, so equal choices compare equal
        if self.storage == "compact":
            from clearstereo.fileio import exr_compression

            exr_compression("zstd")  # this OpenEXR must write it: refused before anything is rendered


# Each backend's own options, declared once on its options class (render.backends, with their types, choices and
# help), are fields of the dataset config: None = not given, the backend's (or the preset's) default. Giving one
# the backend does not take is an error (render.backends.backend_options), so what the manifest records is what
# was applied.
BACKEND_OPTIONS = [name for name in option_fields() if name not in {f.name for f in fields(_DatasetFields)}]
DatasetConfig = make_dataclass(
    "DatasetConfig",
    [(name, option_type(name) | None, field(default=None)) for name in BACKEND_OPTIONS],
    bases=(_DatasetFields,),
)
DatasetConfig.__module__ = __name__  # where pickle (the workers) finds it
DatasetConfig.__doc__ = "What `clearstereo render` is asked for (a preset, a file, --set and flags, layered)."


# Flags of `clearstereo render` and the config field each one sets; a backend's own options
# (render.backends, with their help) each have a flag of their name.
FLAG_FIELDS = {
    "num_scenes": "num_scenes",
    "seed": "seed",
    "backend": "backend",
    "spp": "spp",
    "width": "scene.width",
    "height": "scene.height",
    "exr": "exr",
    "denoise": "denoise",
    "sensor": "scene.camera.sensor.enabled",
    "illuminations": "illuminations",
    "storage": "storage",
    "labels": "labels",
    **{name: name for name, (f, _) in option_fields().items() if "help" in f.metadata},
}


def load_config(
    preset_name: str | None = None,
    config_file: str | None = None,
    sets: list[str] = (),
    mapping: dict | None = None,
    where: str | None = None,
    base: Path | None = None,
    **flags,
) -> DatasetConfig:
    """Preset < config file (or, without one, `mapping`: named `where` in errors, its paths relative to `base`) <
    --set KEY=VALUE < explicit flags (None flags are ignored). A flag and a --set that give one field different
    values are refused. Paths in the file resolve against the file's folder. Each layer is checked on its own,
    so an error names where the bad value came from."""
    import copy

    data: dict = read_mapping(config_file) if config_file else copy.deepcopy(mapping or {})
    if config_file or base is not None:
        _resolve_file_paths(data, Path(config_file).resolve().parent if config_file else Path(base))
    name = preset_name or data.get("preset", "tabletop")
    try:
        base = preset(name)
    except KeyError:
        raise SchemaError(f"--preset: unknown preset {name!r} (available: {', '.join(PRESETS)})") from None
    if not isinstance(data.get("scene", {}), dict):
        raise SchemaError(f"{config_file}: scene: expected a mapping")
    data = {**data, "preset": name, "scene": _merge(base, data.get("scene", {}))}
    fields = {FLAG_FIELDS[k]: (f"--{k.replace('_', '-')}", v) for k, v in flags.items()}
    source = config_file or where or f"--preset {name}"
    return layered_config(DatasetConfig, data, source, list(sets), fields, "scene.camera.baseline=[0.05,0.1]")


def _resolve_file_paths(data: dict, base: Path) -> None:
    scene = data.get("scene")
    if not isinstance(scene, dict):
        return
    for field_name in (*user_folders(), *USER_FILES):
        group, key = field_name.split(".")
        section = scene.get(group)
        if isinstance(section, dict) and isinstance(section.get(key), str):
            section[key] = resolve_path(section[key], base)
    materials = scene.get("materials")
    if isinstance(materials, dict) and isinstance(materials.get("library"), list):
        materials["library"] = [resolve_path(p, base) if isinstance(p, str) else p for p in materials["library"]]


# Weight tables are replaced, not merged: `families: {glassware: 1}` means glassware only.
_WEIGHT_TABLES = {"families", "marks", *MaterialConfig.ROLES}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        nested = isinstance(v, dict) and isinstance(out.get(k), dict) and k not in _WEIGHT_TABLES
        out[k] = _merge(out[k], v) if nested else v
    return out


BACKEND_FIELDS = tuple(option_fields())  # what the config may give a backend (each backend takes its own)


def backend_settings(cfg: DatasetConfig) -> dict:
    """The backend options this config gives; unset ones take the preset's default, else the backend's."""
    given = {k: getattr(cfg, k) for k in BACKEND_FIELDS if getattr(cfg, k) is not None}
    return resolved({**preset_defaults(cfg.preset, cfg.backend), **given}, cfg.backend)


def comparable_config(config: dict) -> dict:
    """A dataset may grow: sample i depends only on (config, seed, i), so the count is not part of its identity.
    The options each backend pins (render.backends.pinned_options: Mitsuba's variant, Cycles' device) are
    compared as used (the renderer record), not as written: pinning the variant that the automatic choice took
    continues the dataset. spp is compared as applied (a preset's default or the one given: a dataset written
    when 64 was every preset's default resumes at 64)."""
    out = {k: v for k, v in config.items() if k not in ("num_scenes", *pinned_options())}
    if out.get("spp") is None:
        out["spp"] = preset_defaults(config.get("preset"), config.get("backend"))["spp"]
    return out


def config_hash(config: dict) -> str:
    """A dataset's identity in 16 hex digits, recorded in each sample's meta.json (`config_sha256`) and compared by
    `check`: the comparable config (`comparable_config`) with the fields at their dataclass defaults left out, so
    a field a later version adds (at a default that reproduces what came before) leaves the hash as it was."""
    import hashlib
    import json

    def flat(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict) and v:
                yield from flat(v, f"{prefix}{k}.")
            else:
                yield f"{prefix}{k}", v

    defaults = dict(flat(to_dict(DatasetConfig())))
    given = {k: v for k, v in flat(comparable_config(config)) if k not in defaults or defaults[k] != v}
    return hashlib.sha256(json.dumps(given, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]
