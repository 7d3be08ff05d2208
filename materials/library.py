"""Material templates (YAML) and sampling concrete `Material`s from them.

A template is a Material whose numbers may be ranges and whose colours may be random, so a new material
class (frosted glass, coloured liquid, brushed metal) is a YAML entry plus a weight in a preset.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any

import numpy as np

from clearstereo.materials.spec import Material, Texture
from clearstereo.schema import SchemaError, from_dict, read_mapping, to_dict

BUILTIN = Path(__file__).with_name("builtin.yaml")


def _number(rng: np.random.Generator, spec: Any, where: str) -> float:
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return float(spec)
    if isinstance(spec, (list, tuple)) and len(spec) == 2 and all(isinstance(v, (int, float)) for v in spec):
        lo, hi = float(spec[0]), float(spec[1])
        if hi < lo:
            raise SchemaError(f"{where}: range [lo, hi] has hi < lo")
        return float(rng.uniform(lo, hi))
    raise SchemaError(f"{where}: expected a number or a [lo, hi] range, got {spec!r}")


def _color(rng: np.random.Generator, spec: Any, where: str) -> tuple[float, float, float]:
    if spec == "random":
        return tuple(float(c) for c in rng.uniform(0.03, 0.9, 3))
    if isinstance(spec, dict):
        if set(spec) == {"choices"} and isinstance(spec["choices"], list) and spec["choices"]:
            return _color(rng, spec["choices"][int(rng.integers(len(spec["choices"])))], f"{where}.choices")
        if set(spec) == {"min", "max"}:
            lo, hi = np.asarray(spec["min"], float), np.asarray(spec["max"], float)
            if lo.shape != (3,) or hi.shape != (3,):
                raise SchemaError(f"{where}: min and max must be [r, g, b]")
            return tuple(float(c) for c in rng.uniform(lo, hi))
    if isinstance(spec, (list, tuple)) and len(spec) == 3 and all(isinstance(v, (int, float)) for v in spec):
        return tuple(float(v) for v in spec)
    raise SchemaError(f"{where}: expected [r, g, b], 'random', {{min, max}} or {{choices}}, got {spec!r}")


def _palette(rng: np.random.Generator, spec: dict, where: str) -> tuple[tuple, tuple]:
    """Two related colours: a light one from `palette` (each channel varied by +-`jitter`), and the same
    darkened by `contrast` (a number or [lo, hi]): a wall's paint and its shadows, a wood's early and late
    growth, a tile and its grout."""
    bad = sorted(set(spec) - {"palette", "contrast", "jitter"})
    if bad:
        raise SchemaError(f"{where}: unknown field {bad[0]!r} (expected palette, contrast, jitter)")
    palette = spec["palette"]
    if not isinstance(palette, list) or not palette:
        raise SchemaError(f"{where}.palette: expected a non-empty list of [r, g, b]")
    base = np.asarray(_color(rng, palette[int(rng.integers(len(palette)))], f"{where}.palette"), float)
    jitter = _number(rng, spec.get("jitter", 0.04), f"{where}.jitter")
    light = np.clip(base * (1 + rng.uniform(-jitter, jitter, 3)), 0, 1)
    contrast = _number(rng, spec.get("contrast", 0.3), f"{where}.contrast")
    if not 0 <= contrast <= 1:
        raise SchemaError(f"{where}.contrast: expected 0..1, got {contrast}")
    return tuple(float(c) for c in light * (1 - contrast)), tuple(float(c) for c in light)


def _texture(rng: np.random.Generator, spec: Any, where: str) -> Texture | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise SchemaError(f"{where}: expected a mapping or null")
    allowed = {"kinds", "scale", "colors", "paths", "resolution"}
    bad = sorted(set(spec) - allowed)
    if bad:
        raise SchemaError(f"{where}: unknown field {bad[0]!r} (expected one of: {', '.join(sorted(allowed))})")
    kinds = spec.get("kinds", ["noise"])
    if not isinstance(kinds, list) or not kinds:
        raise SchemaError(f"{where}.kinds: expected a non-empty list")
    kind = kinds[int(rng.integers(len(kinds)))]
    colors = spec.get("colors", "random")
    if colors == "random":
        # A dark and a light colour: contrast is what makes texture useful to a matcher.
        c0 = tuple(float(c) for c in rng.uniform(0.01, 0.25, 3))
        c1 = tuple(float(c) for c in rng.uniform(0.35, 0.9, 3))
    elif isinstance(colors, dict) and "palette" in colors:
        c0, c1 = _palette(rng, colors, f"{where}.colors")
    elif isinstance(colors, list) and len(colors) == 2:
        c0, c1 = _color(rng, colors[0], f"{where}.colors[0]"), _color(rng, colors[1], f"{where}.colors[1]")
    else:
        raise SchemaError(f"{where}.colors: expected 'random', two colours or {{palette, contrast}}")
    path = None
    if kind == "image":
        paths = spec.get("paths")
        if not isinstance(paths, list) or not paths:
            raise SchemaError(f"{where}.paths: an image texture needs a list of image files")
        path = str(paths[int(rng.integers(len(paths)))])
    data = {
        "kind": kind,
        "colors": [list(c0), list(c1)],
        "scale": _number(rng, spec.get("scale", 8.0), f"{where}.scale"),
        "seed": int(rng.integers(2**31)),
        "angle": float(rng.choice([0.0, 90.0])),
        "path": path,
        "resolution": int(spec.get("resolution", 256)),
    }
    return from_dict(Texture, data, where)


def _pattern_map(rng: np.random.Generator, spec: Any, where: str, kind: str, numbers: dict[str, float]) -> dict | None:
    """A roughness or bump map from its template: one of `kinds` (default `kind`), the `numbers` (name ->
    default; numbers or [lo, hi]), a seed for the pattern, and its resolution."""
    if spec is None:
        return None
    allowed = {"kinds", "resolution", *numbers}
    if not isinstance(spec, dict):
        raise SchemaError(f"{where}: expected a mapping with {', '.join(sorted(allowed))}")
    bad = sorted(set(spec) - allowed)
    if bad:
        raise SchemaError(f"{where}: unknown field {bad[0]!r} (expected one of: {', '.join(sorted(allowed))})")
    kinds = spec.get("kinds", [kind])
    if not isinstance(kinds, list) or not kinds:
        raise SchemaError(f"{where}.kinds: expected a non-empty list")
    out: dict[str, Any] = {"kind": kinds[int(rng.integers(len(kinds)))]}
    out.update({name: _number(rng, spec.get(name, default), f"{where}.{name}") for name, default in numbers.items()})
    return {**out, "seed": int(rng.integers(2**31)), "resolution": int(spec.get("resolution", 256))}


def _medium(rng: np.random.Generator, spec: Any, where: str) -> dict | None:
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise SchemaError(f"{where}: expected a mapping with albedo, density, anisotropy")
    bad = sorted(set(spec) - {"albedo", "density", "anisotropy"})
    if bad:
        raise SchemaError(f"{where}: unknown field {bad[0]!r} (expected one of: albedo, anisotropy, density)")
    out: dict[str, Any] = {}
    if "albedo" in spec:
        out["albedo"] = list(_color(rng, spec["albedo"], f"{where}.albedo"))
    d = spec.get("density")
    if isinstance(d, dict) or (isinstance(d, list) and len(d) == 3):  # one per channel: a coloured clear body (coloured glass)
        out["density"] = list(_color(rng, spec["density"], f"{where}.density"))
    elif "density" in spec:
        out["density"] = _number(rng, spec["density"], f"{where}.density")
    if "anisotropy" in spec:
        out["anisotropy"] = _number(rng, spec["anisotropy"], f"{where}.anisotropy")
    return out


TEMPLATE_FIELDS = (
    "kind", "roughness", "ior", "alpha", "specular", "color", "tint", "texture", "bump_map", "roughness_map", "medium", "booster_class",
)  # fmt: skip


def material_rand(rng: np.random.Generator, template: dict, where: str = "material") -> Material:
    """Sample one concrete Material from a template."""
    t = dict(template)
    data: dict[str, Any] = {"kind": t.pop("kind", None)}
    if data["kind"] is None:
        raise SchemaError(f"{where}.kind: missing required field")
    for key in ("roughness", "ior", "alpha", "specular"):  # alpha: a see-through film; specular: a plastic's coat scale
        if key in t:
            data[key] = _number(rng, t.pop(key), f"{where}.{key}")
    for key in ("color", "tint"):
        if key in t:
            data[key] = list(_color(rng, t.pop(key), f"{where}.{key}"))
    if "texture" in t:
        tex = _texture(rng, t.pop("texture"), f"{where}.texture")
        data["texture"] = None if tex is None else to_dict(tex)
    if "bump_map" in t:
        data["bump_map"] = _pattern_map(rng, t.pop("bump_map"), f"{where}.bump_map", "orange_peel", {"strength": 1.0, "scale": 6.0})
    if "roughness_map" in t:
        data["roughness_map"] = _pattern_map(rng, t.pop("roughness_map"), f"{where}.roughness_map", "smudged", {"high": 0.3, "scale": 4.0})
    if "medium" in t:
        data["medium"] = _medium(rng, t.pop("medium"), f"{where}.medium")
    if "booster_class" in t:
        data["booster_class"] = t.pop("booster_class")
    if t:
        import difflib

        field = sorted(t)[0]
        close = difflib.get_close_matches(field, list(TEMPLATE_FIELDS), 1)
        raise SchemaError(
            f"{where}: unknown field {field!r}" + (f"; did you mean {close[0]!r}?" if close else f" (fields: {', '.join(TEMPLATE_FIELDS)})")
        )
    return from_dict(Material, data, where)


def load_library(paths: list[str] = ()) -> dict[str, dict]:
    """Built-in templates, the plugins' (`clearstereo.materials` entry points), then user YAML files (later files
    override earlier names; a plugin may not). Each is test-sampled, and image texture paths are made absolute
    against the folder of the file that names them (and checked)."""
    library = copy.deepcopy(_file(BUILTIN))
    for name, template in plugin_templates().items():
        library[name] = copy.deepcopy(template)
    for path in map(Path, paths):
        if not path.is_file():
            raise SchemaError(f"scene.materials.library: {str(path)!r} is not a file")
        library.update(copy.deepcopy(_file(path)))
    return library


def _file(path: Path) -> dict[str, dict]:
    st = path.stat()
    return _templates(str(path), st.st_mtime_ns, st.st_size)


@functools.cache
def plugin_templates() -> dict[str, dict]:
    """The templates of every `clearstereo.materials` plugin, by name: each entry point names a YAML file (a
    path) or a mapping of templates; a name the built-in file or another plugin has is refused."""
    from clearstereo import plugins
    from clearstereo.plugins import PluginError

    taken, out = set(_file(BUILTIN)), {}
    for p in plugins.plugins("clearstereo.materials"):
        value = p.load()
        try:
            if isinstance(value, (str, Path)):
                path = Path(value)
                if not path.is_file():
                    raise SchemaError(f"{str(path)!r} is not a file")
                templates = _file(path)
            elif isinstance(value, dict):  # image paths relative to the module that holds it
                import sys

                folder = Path(getattr(sys.modules.get(p.module), "__file__", None) or ".").parent
                templates = {n: _checked(t, folder, str(n)) for n, t in value.items()}
            else:
                raise SchemaError(f"expected a template file's path or a mapping of templates, got {type(value).__name__}")
        except SchemaError as e:
            raise PluginError(f"{p.where()}: {e}") from None
        for name in templates:
            if name in taken:
                raise PluginError(f"{p.where()}: material template {name!r} is registered twice (built in or by another plugin)")
            taken.add(name)
            out[name] = templates[name]
            ORIGIN[name] = p
    return out


ORIGIN: dict = {}  # template name -> the Plugin that gave it (filled by plugin_templates)


def template_plugin(name: str):
    """The plugin that gave template `name`; None for a built-in or a user file's."""
    plugin_templates()
    return ORIGIN.get(name)


@functools.lru_cache(maxsize=16)
def _templates(path: str, mtime_ns: int, size: int) -> dict[str, dict]:
    """One file's templates, read and test-sampled once per process while the file is unchanged (a scene drawn
    without a library at hand would otherwise parse the YAML each time: a third of a room's sampling)."""
    path = Path(path)
    return {name: _checked(template, path.parent, f"{path}: {name}") for name, template in read_mapping(path).items()}


def _checked(template, folder: Path, where: str) -> dict:
    """A template with its image paths made absolute against `folder`, test-sampled (fail early, name the file)."""
    if not isinstance(template, dict):
        raise SchemaError(f"{where}: expected a mapping of material fields")
    template = _resolve_texture_paths(template, folder, where)
    material_rand(np.random.default_rng(0), template, where)
    return template


def _resolve_texture_paths(template: dict, folder: Path, where: str) -> dict:
    tex = template.get("texture")
    if not isinstance(tex, dict) or not isinstance(tex.get("paths"), list):
        return template
    resolved = []
    for k, p in enumerate(tex["paths"]):
        q = Path(str(p)).expanduser()
        q = q if q.is_absolute() else folder / q
        if not q.is_file():
            raise SchemaError(f"{where}.texture.paths[{k}]: image file {str(q)!r} does not exist")
        resolved.append(str(q.resolve()))
    return {**template, "texture": {**tex, "paths": resolved}}
