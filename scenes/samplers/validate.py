"""A scene config checked against what it refers to, before any sample is drawn."""

from __future__ import annotations

import difflib

from clearstereo.fileio import user_folder_files
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.samplers.builder import IMAGE_SUFFIXES

ENV_SUFFIXES = (".exr", ".hdr")
WORLD_CHECKS: dict = {}  # layout -> (cfg, library) -> None: a world's own checks, registered where it is read


def world_check(layout: str):
    """Registers the decorated `(cfg, library) -> None` as layout `layout`'s world check (raises SchemaError)."""

    def register(check):
        WORLD_CHECKS[layout] = check
        return check

    return register


def validate(cfg: SceneConfig, library: dict[str, dict]) -> None:
    """Everything a config refers to, checked before any sample is drawn: each weight table names known
    templates with non-negative weights (one positive), and every user mesh loads."""
    from clearstereo.schema import SchemaError

    # a setting nothing reads is a mistake the user would not see (the image just lacks what they asked for)
    if cfg.world.blend and cfg.layout != "blend":
        raise SchemaError(
            f"scene.world.blend: only the blend layout reads a .blend world (this config's layout is {cfg.layout!r}; use --preset blend)"
        )
    for name, family in FAMILIES.items():
        if family.folder and getattr(cfg.objects, family.folder) and cfg.objects.families.get(name, 0) <= 0:
            raise SchemaError(f"scene.objects.{family.folder}: no family reads it (give scene.objects.families.{name} a weight > 0)")
    for role in cfg.materials.ROLES:
        weights = getattr(cfg.materials, role)
        for name, w in weights.items():
            if name not in library:
                close = difflib.get_close_matches(name, list(library), 1)
                hint = f"did you mean {close[0]}? " if close else ""
                raise SchemaError(f"scene.materials.{role}.{name}: no such material template ({hint}known: {', '.join(sorted(library))})")
            if w < 0:
                raise SchemaError(f"scene.materials.{role}.{name}: weight must be >= 0, got {w}")
        if not any(w > 0 for w in weights.values()):
            raise SchemaError(f"scene.materials.{role}: at least one weight must be > 0 (got {weights})")
    if cfg.materials.texture_dir:
        from PIL import Image

        for f in user_folder_files(cfg.materials.texture_dir, IMAGE_SUFFIXES, "scene.materials.texture_dir"):
            try:
                with Image.open(f) as img:
                    img.verify()
            except Exception as e:  # Pillow raises many kinds for junk files
                raise SchemaError(f"scene.materials.texture_dir: {f}: not a readable image ({e})") from None
    if cfg.lights.environment_dir:
        from clearstereo.fileio import hdr_header_ok

        for f in user_folder_files(cfg.lights.environment_dir, ENV_SUFFIXES, "scene.lights.environment_dir"):
            if not hdr_header_ok(f):
                raise SchemaError(f"scene.lights.environment_dir: {f}: not an OpenEXR or Radiance .hdr file")
    for name, family in FAMILIES.items():  # the user's folders a weighted family draws from, file by file
        if family.check and cfg.objects.families.get(name, 0) > 0:
            folder = family.folder
            try:
                family.check(getattr(cfg.objects, folder))
            except ValueError as e:
                detail = str(e).removeprefix(f"objects.{folder}: ").removeprefix("path: ")
                raise SchemaError(f"scene.objects.{folder}: {detail}") from None
    if cfg.layout in WORLD_CHECKS:  # the world's own checks (registered by the worlds, which stand above)
        WORLD_CHECKS[cfg.layout](cfg, library)
