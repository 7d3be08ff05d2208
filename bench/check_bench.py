"""Does `check`'s photometric test cry wolf, and does it catch a wrong warp? For every sample of the datasets
given: a false alarm is a photometric problem on the sample as rendered; a detection is one on the sample with
its right view moved by 1 px (each way); a sample with too little texture inside surfaces is unjudged. Prints
one JSON object per dataset size, and the same for the rule before surfaces and noise were taken into account
(`--old`: every textured matte pixel two pixels in from a silhouette, no noise margin).

Usage: python bench/check_bench.py DATASET [DATASET ...] [--old]
"""

from __future__ import annotations

import argparse
import collections
import json

import numpy as np

from clearstereo.dataset import check
from clearstereo.sample_format import sample_folders


def moved(img: np.ndarray, by: int) -> np.ndarray:
    """The image's content moved `by` pixels to the right (edge columns repeated)."""
    if by > 0:
        return np.concatenate([np.repeat(img[:, :1], by, 1), img[:, :-by]], 1)
    return np.concatenate([img[:, -by:], np.repeat(img[:, -1:], -by, 1)], 1)


def photometric(s: dict) -> tuple[bool, bool]:
    """(a photometric problem was found, the sample was judged)."""
    unjudged: list[str] = []
    problems = check.consistency_problems(s, unjudged)
    return any(p.startswith("photometric") for p in problems), not unjudged


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("datasets", nargs="+")
    ap.add_argument("--old", action="store_true", help="the rule before: no surface test, no noise margin")
    ap.add_argument("--radius", type=int, help=f"PHOTO_SURFACE_RADIUS (default {check.PHOTO_SURFACE_RADIUS})")
    ap.add_argument("--sigmas", type=float, help=f"PHOTO_SIGMAS (default {check.PHOTO_SIGMAS})")
    ap.add_argument("--tile", type=int, help=f"PHOTO_TILE (default {check.PHOTO_TILE})")
    args = ap.parse_args()
    if args.tile is not None:
        check.PHOTO_TILE = args.tile
    if args.radius is not None:
        check.PHOTO_SURFACE_RADIUS = args.radius
    if args.sigmas is not None:
        check.PHOTO_SIGMAS = args.sigmas
    if args.old:
        check.PHOTO_SURFACE_RADIUS, check.PHOTO_SIGMAS = -1, 0.0  # -1 (+1 with a sensor's 3x3 mean): no neighbourhood
    fields = ("samples", "judged", "false_alarms", "caught_moved_+1px", "caught_moved_-1px")
    rows = collections.defaultdict(lambda: dict.fromkeys(fields, 0))
    for root in args.datasets:
        for folder in sample_folders(root):
            s = check.load_sample(folder)
            s.update({"meta": check.read_json(folder / "meta.json"), "scene": {}})
            key = f"{s['left'].shape[1]}x{s['left'].shape[0]} spp{s['meta'].get('spp')}"
            alarm, judged = photometric(s)
            r = rows[key]
            r["samples"] += 1
            r["judged"] += judged
            r["false_alarms"] += alarm
            for by in (1, -1):
                caught, _ = photometric({**s, "right": moved(s["right"], by)})
                r[f"caught_moved_{by:+d}px"] += caught and judged  # among the samples the test can judge
    total = {k: sum(r[k] for r in rows.values()) for k in fields}
    rule = "old" if args.old else f"new (radius {check.PHOTO_SURFACE_RADIUS}, {check.PHOTO_SIGMAS:g} sigmas)"
    out = {"rule": rule, "by_size": dict(sorted(rows.items())), "all": total}
    for v in [*out["by_size"].values(), out["all"]]:
        v["false_alarm_rate"] = round(v["false_alarms"] / v["samples"], 4)
        for by in ("+1", "-1"):
            v[f"detection_rate_{by}px"] = round(v[f"caught_moved_{by}px"] / max(v["judged"], 1), 4)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
