"""Matplotlib for the figures `stats` and `compare` write: the Agg backend (files only), quiet logs, atomic PNGs."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    import logging

    import matplotlib

    logging.getLogger("matplotlib").setLevel(logging.WARNING)  # its font-cache and category notes are not ours
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: Path, dpi: int = 90) -> Path:
    out = Path(out)
    tmp = out.with_name(f".{out.name}.tmp")
    fig.savefig(tmp, format="png", dpi=dpi)
    pyplot().close(fig)
    tmp.replace(out)
    return out
