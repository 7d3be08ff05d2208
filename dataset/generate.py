"""Dataset generation: validate everything first, then render this shard's missing or broken samples (resumable),
or repair the ones `check` rejects."""

from __future__ import annotations

import errno
import logging
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from clearstereo.dataset.config import DatasetConfig, DatasetError
from clearstereo.dataset.manifest import (
    check_compatible,
    clean_temp,
    is_complete,
    manifest_lock,
    new_manifest,
    read_manifest,
    update_manifest,
)
from clearstereo.dataset.sample import ASSETS
from clearstereo.dataset.user_files import check_user_files, mirror_user_folders, with_dataset_folders
from clearstereo.dataset.workers import die_with_parent, render_index, worker_backend, worker_render
from clearstereo.errors import UserError
from clearstereo.fileio import check_writable_dir, write_json
from clearstereo.render.backends import BACKENDS, world_refusal
from clearstereo.sample_format import sample_dir, sample_folders
from clearstereo.schema import SchemaError, from_dict

log = logging.getLogger("clearstereo.render")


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


# What a dataset folder holds at its top: its own files, and what `preview` and `stats` write there by default.
DATASET_ENTRIES = {"manifest.json", ".manifest.lock", "scenes", ASSETS, "preview.png", "stats.json", "stats.png"}


def _disk_full(e: OSError) -> bool:
    return e.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


def prepare(out: Path, cfg: DatasetConfig, overwrite: bool = False):
    """Validate everything before anything is written: the output folder, the templates and the files the
    config refers to, the backend with its variant and device; then an existing dataset's compatibility.
    Returns (material library, backend, the dataset's manifest or None, the config with the dataset's own
    copies of the user's folders)."""
    from clearstereo.materials.library import load_library
    from clearstereo.scenes.samplers.validate import validate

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
    if effective.scene.layout == "blend" and not BACKENDS[cfg.backend][0].DRAWS_BLEND_ITSELF:
        from clearstereo.scenes.worlds.blendroom import translation_refused

        refusal = world_refusal(cfg.backend, Path(effective.scene.world.blend).name, translation_refused(effective.scene, library))
        if refusal:
            raise SchemaError(refusal)
    backend = worker_backend(cfg)  # builds it: a missing renderer, variant or GPU fails here
    manifest = None if overwrite else read_manifest(out)
    if manifest is not None:
        check_compatible(manifest, cfg, backend.info(), out)
        check_user_files(cfg, manifest.get("user_files", {}), out)
    return library, backend, manifest, effective


def generate(
    out: str | Path, cfg: DatasetConfig, shard: tuple[int, int] = (0, 1), workers: int = 1, overwrite: bool = False, progress: bool = True
) -> dict:
    """Render this shard's missing or broken samples. Returns a summary with counts and timings."""
    from tqdm import tqdm

    out = Path(out)
    t_start = time.perf_counter()
    library, backend, manifest, effective = prepare(out, cfg, overwrite)
    before = set(os.listdir(out)) if out.is_dir() else None  # what to leave if the first sample fails on bad input
    try:
        (out / "scenes").mkdir(parents=True, exist_ok=True)
        records = mirror_user_folders(out, cfg, None if manifest is None else manifest.get("user_files"))
        with manifest_lock(out):
            current = None if overwrite else read_manifest(out)
            write_json(
                out / "manifest.json", {**new_manifest(cfg, backend.info(), current), **({"user_files": records} if records else {})}
            )
    except OSError as e:
        raise DatasetError(f"--out {str(out)!r}: cannot write there ({e.strerror})") from None
    mine = list(range(shard[0], cfg.num_scenes, shard[1]))
    clean_temp(out, mine)
    todo = [i for i in mine if overwrite or not is_complete(sample_dir(out, i))]
    log.info("%d samples in shard %d/%d, %d already done, %d to render", len(mine), *shard, len(mine) - len(todo), len(todo))
    timings, undo = [], False
    bar = tqdm(total=len(todo), desc=f"render {out.name}", unit="pair", disable=not progress or not todo)
    try:
        if workers <= 1:
            for i in todo:
                timings.append(render_index(out, effective, i, library))
                bar.update()
        else:
            import multiprocessing as mp

            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
                for _, t in pool.map(worker_render, [(str(out), effective, i) for i in todo]):
                    timings.append(t)
                    bar.update()
    except UserError:
        undo = manifest is None and shard[1] == 1 and not sample_folders(out)  # a new dataset's first sample failed
        raise
    except OSError as e:
        if not _disk_full(e):
            raise
        raise DatasetError(
            f"{out}: no space left on the device ({len(timings)} new samples finished; every complete sample is kept "
            "and counted): free space and run the same command to resume"
        ) from None
    finally:
        bar.close()
        if undo:
            _leave_as_it_was(out, before)
        else:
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


def _leave_as_it_was(out: Path, before: set[str] | None) -> None:
    """Remove what this run created in `out` (the manifest, its lock, the copies of the user's files, the
    empty scenes/), or `out` itself if it did not exist: the folder as it was before the command."""
    import shutil

    if before is None:
        shutil.rmtree(out, ignore_errors=True)
        return
    for name in set(os.listdir(out)) - before:
        p = out / name
        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)


def repair(out: str | Path, progress: bool = True) -> dict:
    """Re-render exactly the samples that fail `check` (and the missing ones), from the manifest's config."""
    from tqdm import tqdm

    from clearstereo.dataset.check import check_dataset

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
