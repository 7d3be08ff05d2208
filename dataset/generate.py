"""Dataset generation: validate everything first, then render this shard's missing or broken samples (resumable),
or repair the ones `check` rejects."""

from __future__ import annotations

import errno
import logging
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from clearstereo.dataset.claims import try_claim
from clearstereo.dataset.config import DatasetConfig, DatasetError, config_hash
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
from clearstereo.sample_format import counted_indices, present_indices, sample_dir, sample_folders
from clearstereo.schema import SchemaError, from_dict, to_dict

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
    if overwrite and shard[1] > 1:
        raise DatasetError(
            f"--overwrite with shard {shard[0]}/{shard[1]}: a shard replaces only its own samples, so the shards of one "
            "array would each reset the dataset; remove the old dataset first (or run --overwrite once without shards)"
        )
    library, backend, manifest, effective = prepare(out, cfg, overwrite)
    before = set(os.listdir(out)) if out.is_dir() else None  # what to leave if the first sample fails on bad input
    try:
        (out / "scenes").mkdir(parents=True, exist_ok=True)
        records = mirror_user_folders(out, cfg, None if manifest is None else manifest.get("user_files"))
        with manifest_lock(out):
            current = None if overwrite else read_manifest(out)
            manifest_now = {**new_manifest(cfg, backend.info(), current), **({"user_files": records} if records else {})}
            write_json(out / "manifest.json", manifest_now)
    except OSError as e:
        raise DatasetError(f"--out {str(out)!r}: cannot write there ({e.strerror})") from None
    mine = list(range(shard[0], cfg.num_scenes, shard[1]))
    _clean_leftovers(out, mine)
    # A sample the manifest counts is trusted while its folder is there (it was whole when counted; `check`
    # reads every file): a run's start costs one listing of scenes/, not a read of every sample.
    counted, present = counted_indices(manifest_now), present_indices(out)
    unsure = [i for i in mine if overwrite or i not in counted or i not in present]
    found = [] if overwrite else [i for i in unsure if i in present and is_complete(sample_dir(out, i), manifest_now)]
    todo = sorted(set(unsure) - set(found))
    finished = list(found)  # counted at the end: those found whole (a killed run's) and those rendered
    log.info("%d samples in shard %d/%d, %d already done, %d to render", len(mine), *shard, len(mine) - len(todo), len(todo))
    timings, undo = [], False
    bar = tqdm(total=len(todo), desc=f"render {out.name}", unit="pair", disable=not progress or not todo)
    try:
        _render_claimed(out, effective, todo, library, workers, lambda i: not overwrite and is_complete(sample_dir(out, i), manifest_now),
                        timings, finished, bar, config_hash(to_dict(cfg)))  # fmt: skip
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
                if overwrite:
                    _drop_beyond(out, cfg.num_scenes)
                counts = update_manifest(out, finished)
            except OSError as e:
                log.warning("manifest.json not updated (%s); `clearstereo check` recounts the samples", e.strerror)
                counts = {"present": None, "expected": cfg.num_scenes}
    seconds = time.perf_counter() - t_start
    summary = {
        "rendered": len(timings),
        **counts,
        "seconds": round(seconds, 2),
        "pairs_per_min": round(60 * len(timings) / seconds, 2) if timings else 0.0,
        "out": str(out),
    }
    if timings:
        summary["mean_timings_s"] = {k: round(sum(t.get(k, 0.0) for t in timings) / len(timings), 4) for k in timings[0]}
    return summary


CLAIM_POLL_S = 2.0  # how often a run looks again at samples another run is rendering


def _render_claimed(
    out: Path, cfg: DatasetConfig, todo: list[int], library, workers: int, done, timings: list, finished: list, bar, identity: str
) -> None:
    """Render `todo` (appending each one's timings and index), each sample under its claim (dataset.claims), at most `workers` at a time: a sample
    another run has claimed is left to it and looked at again once this run has nothing else to do; rendered
    there meanwhile (`done(i)`), it is dropped; its claimant dead, it is taken over, its leftovers cleaned under
    the claim (never another live run's temp folder; those of earlier runs were cleaned at the start, since a
    listing of scenes/ a sample would cost a run in proportion to the dataset's size squared)."""
    import collections
    from concurrent.futures import FIRST_COMPLETED, wait

    queue, deferred, in_flight, taken = collections.deque(todo), [], {}, set()
    pool = None
    if workers > 1:
        import multiprocessing as mp

        pool = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=die_with_parent, initargs=(os.getpid(),))
    said = False
    try:
        while queue or in_flight or deferred:
            while queue and len(in_flight) < max(1, workers):
                i = queue.popleft()
                claim = try_claim(out, i)
                if claim is None:
                    deferred.append(i)
                    continue
                if i in taken:  # a dead claimant's leftovers (the others were cleaned at the start)
                    clean_temp(out, [i])
                if done(i):  # another run finished it between our look and our claim
                    claim.release()
                    bar.total -= 1
                    continue
                if pool is None:
                    try:
                        timings.append(render_index(out, cfg, i, library, identity))
                        finished.append(i)
                    finally:
                        claim.release()
                    bar.update()
                else:
                    in_flight[pool.submit(worker_render, (str(out), cfg, i, identity))] = claim
            if in_flight:
                ready, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for f in ready:
                    in_flight.pop(f).release()
                    i, t = f.result()
                    timings.append(t)
                    finished.append(i)
                    bar.update()
            elif deferred:
                if not said:
                    log.info(
                        "%d samples are being rendered by another run into this folder: waiting for them (taken over if it stops)",
                        len(deferred),
                    )
                    said = True
                time.sleep(CLAIM_POLL_S)
                left = [i for i in deferred if not done(i)]
                taken.update(left)
                bar.total -= len(deferred) - len(left)
                queue.extend(left)
                deferred = []
    finally:
        for claim in in_flight.values():
            claim.release()
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _clean_leftovers(out: Path, indices: list[int]) -> None:
    """What killed runs left of these samples (half-written folders, a swapped-out old copy, put back where its
    new one never arrived), each under the sample's claim: a live run's temp folder is never touched."""
    from clearstereo.dataset.sample import leftover

    names = {f"{i:06d}": i for i in indices}
    for name in sorted({(leftover(p) or (None, None))[1] for p in (out / "scenes").glob(".*")} & set(names)):
        claim = try_claim(out, names[name])
        if claim is not None:
            try:
                clean_temp(out, [names[name]])
            finally:
                claim.release()


def _drop_beyond(out: Path, n: int) -> None:
    """--overwrite replaces the whole dataset: samples of the old one at indices the new one does not have are
    removed once the run ends (those below are replaced one by one, and a sample of the old dataset left by a
    killed run is never adopted: `is_complete` compares its provenance)."""
    import shutil

    for folder in sample_folders(out):
        if int(folder.name) >= n:
            shutil.rmtree(folder, ignore_errors=True)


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


def repair(out: str | Path, progress: bool = True, workers: int = 1, shard: tuple[int, int] = (0, 1)) -> dict:
    """Re-render exactly the samples that fail `check` (and the missing ones), from the manifest's config; with
    a shard, only its samples (a cluster repairs as it checks), then counted as a run's are. Without, the
    manifest is recounted from the disk."""
    from tqdm import tqdm

    from clearstereo.dataset.check import survey

    out = Path(out)
    manifest = read_manifest(out)
    if manifest is None:
        raise DatasetError(f"{out}: no manifest.json (not a clearstereo dataset, or made before it was written)")
    try:
        cfg = from_dict(DatasetConfig, manifest["config"], f"{out / 'manifest.json'}: config")
    except SchemaError as e:
        from clearstereo.plugins import absent

        raise SchemaError(f"{e}{absent(manifest.get('plugins', {}))}") from None
    library, backend, _, effective = prepare(out, cfg)
    found = survey(out, workers, shard)
    indices = sorted(int(k) for k in found.bad if k.isdigit())
    present = present_indices(out)
    indices = sorted(set(indices) | (set(range(shard[0], cfg.num_scenes, shard[1])) - present))
    for i in tqdm(indices, desc=f"repair {out.name}", unit="pair", disable=not progress or not indices):
        render_index(out, effective, i, library, config_hash(manifest["config"]))
    if shard[1] > 1:  # this shard's samples added to the counts, as a run's end adds them
        counts = update_manifest(out, indices)
    else:  # counted anew from what the check found whole and what was rendered again (no sample read twice)
        counts = update_manifest(out, sorted(found.complete | set(indices)), fresh=True)
    return {"repaired": indices, "survey": found, **counts}
