"""Does `check`'s photometric test cry wolf, and does it catch a wrong warp? For every sample of the datasets
given: a false alarm is a photometric problem on the sample as rendered; a detection is one on the sample with
its right view moved by 1 px (each way), counted on the samples the test judges (this checkout: those it has
the power for; an older one, with `PYTHONPATH` pointing at it: those with its minimum of textured matte
pixels). Prints one JSON object, per image size and spp and in all, with the time the consistency checks took a
sample as rendered (loading left out).

Usage: python bench/check_bench.py DATASET [DATASET ...]
       PYTHONPATH=/tmp/old python bench/check_bench.py DATASET ...   (the rule of a checkout before, as an A/B)
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np
import record

from clearstereo.dataset import check
from clearstereo.sample_format import sample_folders


def moved(img: np.ndarray, by: int) -> np.ndarray:
    """The image's content moved `by` pixels to the right (edge columns repeated)."""
    if by > 0:
        return np.concatenate([np.repeat(img[:, :1], by, 1), img[:, :-by]], 1)
    return np.concatenate([img[:, -by:], np.repeat(img[:, -1:], -by, 1)], 1)


def photometric(s: dict) -> tuple[bool, bool, float]:
    """(a photometric problem was found, the sample was judged, the seconds `check`'s consistency checks took)."""
    t0 = time.perf_counter()
    if not hasattr(check, "photometric_test"):  # a checkout before the power test: judged by its pixel minimum
        problems = check.consistency_problems(s)
        seconds = time.perf_counter() - t0
        return any(p.startswith("photometric") for p in problems), _enough_pixels(s), seconds
    unjudged: list[str] = []
    problems = check.consistency_problems(s, unjudged)
    return any(p.startswith("photometric") for p in problems), not unjudged, time.perf_counter() - t0


def _enough_pixels(s: dict) -> bool:
    """The gate of the rule before: PHOTO_MIN_PIXELS textured matte pixels two in from silhouettes."""
    vis, dl = s["occ_left"] == 255, s["disp_left"]
    _, ok = check.sample_right_at(s["disp_right"], dl)
    core = check._interior(check._interior(vis, dl) & ok, dl)
    left = check._box3(s["left"]) if s["meta"].get("sensor") else s["left"]
    return int((core & (s["class_left"] == 0) & check._textured(left)).sum()) >= check.PHOTO_MIN_PIXELS


def _load_all(folder):
    from clearstereo import sample_format

    return sample_format.load(folder, [f.key for f in sample_format.FILES if f.key not in ("scene", "meta")])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("datasets", nargs="+")
    ap.add_argument("--radius", type=int, help=f"PHOTO_SURFACE_RADIUS (default {getattr(check, 'PHOTO_SURFACE_RADIUS', None)})")
    ap.add_argument("--sigmas", type=float, help=f"PHOTO_SIGMAS (default {getattr(check, 'PHOTO_SIGMAS', None)})")
    ap.add_argument("--tile", type=int, help=f"PHOTO_TILE (default {getattr(check, 'PHOTO_TILE', None)})")
    args = ap.parse_args()
    if args.tile is not None:
        check.PHOTO_TILE = args.tile
    if args.radius is not None:
        check.PHOTO_SURFACE_RADIUS = args.radius
    if args.sigmas is not None:
        check.PHOTO_SIGMAS = args.sigmas
    fields = ("samples", "judged", "false_alarms", "caught_moved_+1px", "caught_moved_-1px")
    rows = collections.defaultdict(lambda: {**dict.fromkeys(fields, 0), "check_s": 0.0})
    for root in args.datasets:
        for folder in sample_folders(root):
            s = check.load_sample(folder) if hasattr(check, "photometric_test") else _load_all(folder)
            s.update({"meta": check.read_json(folder / "meta.json"), "scene": {}})
            key = f"{s['left'].shape[1]}x{s['left'].shape[0]} spp{s['meta'].get('spp')}"
            alarm, judged, seconds = photometric(s)
            r = rows[key]
            r["check_s"] += seconds
            r["samples"] += 1
            r["judged"] += judged
            r["false_alarms"] += alarm
            for by in (1, -1):
                caught, _, _ = photometric({**s, "right": moved(s["right"], by)})
                r[f"caught_moved_{by:+d}px"] += caught and judged  # among the samples the test can judge
    total = {k: sum(r[k] for r in rows.values()) for k in (*fields, "check_s")}
    rule = (
        f"power test (radius {check.PHOTO_SURFACE_RADIUS}, {check.PHOTO_SIGMAS:g} sigmas)"
        if hasattr(check, "photometric_test")
        else "before"
    )
    out = {"rule": rule, "by_size": dict(sorted(rows.items())), "all": total}
    for v in [*out["by_size"].values(), out["all"]]:
        v["false_alarm_rate"] = round(v["false_alarms"] / v["samples"], 4)
        v["check_ms_per_sample"] = round(1000 * v.pop("check_s") / v["samples"], 1)
        for by in ("+1", "-1"):
            v[f"detection_rate_{by}px"] = round(v[f"caught_moved_{by}px"] / max(v["judged"], 1), 4)
    print(record.dumps(out, {d: d for d in args.datasets}))


if __name__ == "__main__":
    main()
