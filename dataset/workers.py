"""Rendering sample i: in this process or in a pool of worker processes, each building its backend and reading
the material templates once."""

from __future__ import annotations

import logging
import os
from pathlib import Path

from clearstereo.dataset.config import DatasetConfig, backend_settings
from clearstereo.dataset.sample import render_sample
from clearstereo.sample_format import sample_dir
from clearstereo.scenes.samplers.illumination import relight
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand

_WORKER: dict = {}  # this process's backend and material library, built once


def worker_backend(cfg: DatasetConfig):
    from clearstereo.render.backends import make_backend

    options = backend_settings(cfg)
    key = (cfg.backend, tuple(options.items()))
    if _WORKER.get("key") != key:
        _WORKER["backend"] = make_backend(cfg.backend, **options)
        _WORKER["key"] = key
    return _WORKER["backend"]


def render_index(out: Path, cfg: DatasetConfig, index: int, library: dict | None = None, config_sha256: str | None = None) -> dict:
    """Render sample `index` of the dataset `cfg` describes (its user folders resolved to the dataset's copies);
    `config_sha256`: the dataset's config hash (dataset.config.config_hash of the config as the manifest holds it)."""
    seed = sample_seed(cfg.seed, index)
    scene = scene_rand(seed, cfg.scene, library)
    render_seed = int(seed.generate_state(1)[0])
    backend = worker_backend(cfg)
    meta = {
        "index": index,
        "dataset_seed": cfg.seed,
        "seed_entropy": [cfg.seed, index],
        "preset": cfg.preset,
        "spp": backend.spp,  # as applied (a preset's default or the one given)
        **({"config_sha256": config_sha256} if config_sha256 else {}),
    }
    relit = [relight(scene, seed, k, cfg.scene) for k in range(1, cfg.illuminations)]
    return render_sample(
        sample_dir(out, index), scene, backend, render_seed, meta, exr=cfg.exr, relit=relit, storage=cfg.storage, labels=cfg.labels
    )


def worker_render(args) -> tuple[int, dict]:
    from clearstereo.materials.library import load_library

    out, cfg, index, config_sha256 = args
    key = ("library", tuple(cfg.scene.materials.library))
    if key not in _WORKER:  # read the YAML templates once per worker process, not once per sample
        _WORKER[key] = load_library(cfg.scene.materials.library)
    return index, render_index(Path(out), cfg, index, _WORKER[key], config_sha256)


def die_with_parent(parent: int) -> None:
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
