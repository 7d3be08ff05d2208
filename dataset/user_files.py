"""The user's folders and files a config names (textures, HDRIs, meshes, glTF assets, a .blend world), mirrored
inside the dataset so that a moved dataset still renders."""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path

from clearstereo.dataset.config import DatasetConfig, DatasetError
from clearstereo.dataset.sample import ASSETS
from clearstereo.fileio import atomic_write, file_sha256
from clearstereo.scenes.description.config import USER_FILES, user_folders

log = logging.getLogger("clearstereo.render")


def _folder_fields(cfg: DatasetConfig, fields=None):
    for field_name in user_folders() if fields is None else fields:
        group, name = field_name.split(".")
        yield field_name, getattr(cfg.scene, group), name


def _file_fields(cfg: DatasetConfig):
    return _folder_fields(cfg, USER_FILES)


def _mirrored_file(out: Path, field_name: str, src) -> Path:
    return out / ASSETS / "folders" / field_name / Path(src).name


def mirror_user_folders(out: Path, cfg: DatasetConfig, recorded: dict | None = None) -> dict:
    """Copies (hard links where the disk allows) of every file in the config's user folders, and of its user
    files (a .blend world), under DIR/assets/folders/<field>/, same relative paths: a moved dataset still draws new
    samples and re-renders broken ones with the same picks when the original folders are gone.

    `recorded`: the manifest's `user_files` of a dataset being continued (None for a new one, whose stale copies
    are replaced). Returns the records to keep in the manifest: for each user file, the hash of the user's file
    and of the dataset's copy, the two worlds its samples may come from."""
    for field_name, group, name in _folder_fields(cfg):
        src = getattr(group, name)
        if not src or not Path(src).is_dir() or Path(src).resolve() == (out / ASSETS / "folders" / field_name).resolve():
            continue
        for f in sorted(q for q in Path(src).rglob("*") if q.is_file()):
            _mirror(f, out / ASSETS / "folders" / field_name / f.relative_to(src))
    records = dict(recorded or {})
    for field_name, group, name in _file_fields(cfg):
        src = getattr(group, name)
        if not src or not Path(src).is_file() or field_name in records:
            continue
        dst = _mirrored_file(out, field_name, src)
        if Path(src).resolve() != dst.resolve():  # a .blend with its images packed in: it renders without the user's folders
            from clearstereo.scenes.worlds.blendfile import packed_copy

            packed_copy(src, dst)
        records[field_name] = {"file": Path(src).name, "sha256": file_sha256(src), "copy_sha256": file_sha256(dst)}
    return records


def check_user_files(cfg: DatasetConfig, recorded: dict, where: Path) -> None:
    """A dataset's samples come from one world: a user file edited since the dataset was started is refused
    (growing it would mix two worlds that `check` could not tell apart by their labels)."""
    for field_name, group, name in _file_fields(cfg):
        src, rec = getattr(group, name), recorded.get(field_name)
        if not src or not rec or not Path(src).is_file():
            continue
        now = file_sha256(src)
        if now not in (rec["sha256"], rec.get("copy_sha256")):
            raise DatasetError(
                f"scene.{field_name}: {src} has changed since the dataset in {where} was started (sha256 {rec['sha256']} "
                f"then, {now} now): its samples would come from two worlds; render into another --out, or --overwrite "
                f"(the dataset's copy of the old file is {_mirrored_file(where, field_name, src)})"
            )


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
