"""A sample being rendered is claimed: runs that share a dataset folder (two `render` commands at once, not as
shards) split its samples instead of both rendering all of them, and a claimant that dies frees its samples.

A claim is an exclusive `flock` on `scenes/.claim-NNNNNN`, held by the process that renders the sample (the
parent of a worker pool holds its workers' claims: a pool dies with its parent). The kernel drops the lock when
the process dies, however it dies, so a killed claimant's sample is taken over by the next run that asks. The
file is removed when the claim is released; whoever locks a removed file looks at the sample again, finds it
complete, and leaves it.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

PREFIX = ".claim-"


class Claim:
    def __init__(self, path: Path, fd: int):
        self.path, self.fd = path, fd

    def release(self) -> None:
        if self.fd < 0:
            return
        try:
            os.unlink(self.path)
        except FileNotFoundError:
            pass
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = -1


def try_claim(out: Path, index: int) -> Claim | None:
    """This process's claim on sample `index`, or None while another live process holds it."""
    path = Path(out) / "scenes" / f"{PREFIX}{index:06d}"
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return Claim(path, fd)
