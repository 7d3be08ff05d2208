"""Blender's Python module (`bpy`), imported only where a command needs it, and its C-level output kept quiet."""

from __future__ import annotations

import contextlib
import os

from clearstereo.errors import UserError


class BlenderMissing(UserError, RuntimeError):
    pass


def bpy_module():
    try:
        import bpy
    except ImportError as e:
        raise BlenderMissing(
            f"Blender's Python module is not installed ({e}); run: pip install 'bpy==5.0.1' (Python 3.11; it needs numpy<2)"
        ) from None
    return bpy


@contextlib.contextmanager
def quiet_stdout(stderr: bool = False):
    """Cycles and write_still print to the C-level stdout ("Saved: ..."): keep progress bars and logs clean.
    `stderr` too: opening a user's .blend wakes Cycles, which warns of GPU libraries it does not find."""
    import sys

    fds = (1, 2) if stderr else (1,)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in fds:
            os.dup2(devnull, fd)
        yield
    finally:
        for fd, keep in zip(fds, saved):
            os.dup2(keep, fd)
            os.close(keep)
        os.close(devnull)
