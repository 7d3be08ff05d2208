"""Which samples this process renders: `--shard I/N`, or a SLURM job array's task."""

from __future__ import annotations

import os
import re

from clearstereo.dataset.config import DatasetError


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
