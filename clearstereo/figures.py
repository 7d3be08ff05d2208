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
    from clearstereo.fileio import atomic_write

    try:
        return atomic_write(out, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi))
    finally:
        pyplot().close(fig)


def _undrawn_tick_labels(fig) -> set[int]:
    """ids of the tick labels matplotlib keeps but does not draw: those of ticks beyond the axis' view limits."""
    out = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            eps = 1e-9 * max(abs(lo), abs(hi), 1.0)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not lo - eps <= tick.get_loc() <= hi + eps:
                    out |= {id(tick.label1), id(tick.label2)}
    return out


def text_overlaps(fig) -> list[tuple[str, str]]:
    """Pairs of visible texts (titles, axis and tick labels, legends) whose boxes overlap, or that leave the
    figure: what a reader would see as a collision or a cut-off."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    boxes, seen = [], _undrawn_tick_labels(fig)
    from matplotlib.text import Text

    for t in fig.findobj(Text):  # (a legend's TextArea wraps one of these: counted once)
        if id(t) in seen or not t.get_visible() or not t.get_text().strip():
            continue
        seen.add(id(t))
        box = t.get_window_extent(renderer)
        inside = box.x1 > frame.x0 and box.x0 < frame.x1 and box.y1 > frame.y0 and box.y0 < frame.y1
        if box.width > 0 and box.height > 0 and inside:  # wholly outside: a tick beyond the limits, never drawn
            boxes.append((t.get_text(), box))
    out = [
        (name, "the figure's edge")
        for name, b in boxes
        if b.x0 < frame.x0 - 1 or b.x1 > frame.x1 + 1 or b.y0 < frame.y0 - 1 or b.y1 > frame.y1 + 1
    ]
    for i, (na, a) in enumerate(boxes):
        for nb, b in boxes[i + 1 :]:
            if a.x0 < b.x1 - 1 and b.x0 < a.x1 - 1 and a.y0 < b.y1 - 1 and b.y0 < a.y1 - 1:
                out.append((na, nb))
    return out
