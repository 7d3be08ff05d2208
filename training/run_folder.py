"""A training run's folder: never replaced silently (a run is continued with --resume or replaced with
--overwrite), created before the first step, its log cut back to the resumed step."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from clearstereo.errors import UserError
from clearstereo.fileio import atomic_write_text, check_writable_dir

log = logging.getLogger("clearstereo.train")


class RunFolderError(UserError):
    """--out cannot take this run (holds another, is a file, is not writable)."""


RUN_FILES = ("checkpoints", "train.jsonl", "val.jsonl", "config.json", "tb")
NO_STEP = "(no checkpoint saved)"  # marks a held run that never saved a checkpoint: it is replaced, not refused


def _logged_steps(path: Path) -> int:
    try:
        return sum(1 for line in path.read_text().splitlines() if line.strip())
    except OSError:
        return 0


def check_run_folder(out: Path, resume: bool, overwrite: bool) -> list[str]:
    """Never replace a run silently: a folder holding one is continued (--resume) or replaced (--overwrite).
    Reads only; returns the run files found."""
    if resume and overwrite:
        raise RunFolderError("give either --resume or --overwrite, not both")
    held = [name for name in RUN_FILES if (out / name).exists()]
    if held and not resume and not any((out / "checkpoints").glob("*.pt*")):
        logged = _logged_steps(out / "train.jsonl")
        took = f"it logged {logged} step{'s' if logged != 1 else ''}, " if logged else ""
        log.info("%s holds a run that never saved a checkpoint (%s%s): starting it again", out, took, ", ".join(held))
        return [*held, NO_STEP]
    if resume and not (out / "checkpoints" / "trainer_state.pt").is_file():
        raise RunFolderError(
            f"--resume: {out / 'checkpoints' / 'trainer_state.pt'} does not exist (nothing to resume; drop --resume to start)"
        )
    if held and not resume and not overwrite:
        raise RunFolderError(
            f"--out {out}: holds a run ({', '.join(held)}); add --resume to continue it, --overwrite to replace it, or choose another --out"
        )
    check_writable_dir(out, "--out")
    return held


def prepare_run_folder(out: Path, held: list[str], overwrite: bool) -> None:
    if overwrite or NO_STEP in held:
        import shutil

        for name in (n for n in held if n != NO_STEP):
            (shutil.rmtree if (out / name).is_dir() else os.remove)(out / name)
    try:
        (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RunFolderError(f"--out {out}: cannot create the run folder ({e.strerror})") from None


def truncate_log(path: Path, step: int) -> None:
    """On resume, drop log lines past the resumed step so the log reads as one run."""
    if not path.exists():
        return
    keep = [line for line in path.read_text().splitlines() if line.strip() and json.loads(line)["step"] <= step]
    atomic_write_text(path, "".join(line + "\n" for line in keep))
