"""How well exposed a preset's images are: the share of clipped and of near-black pixels over many samples.

Renders N samples of a preset into a temporary dataset (Mitsuba, as `clearstereo render` does) and reads the
left images back. Prints one JSON object.
Usage: python bench/exposure_stats.py [--preset room] [--num 100] [--size 160x90] [--spp 16]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CLIPPED = 254  # an 8-bit sRGB channel at or above this is saturated
BLACK = 10  # an 8-bit sRGB luminance below this is near black


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="room")
    ap.add_argument("--num", type=int, default=100)
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from clearstereo import sample_format

    w, h = args.size.split("x")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ds"
        cmd = [
            sys.executable,
            "-m",
            "clearstereo",
            "render",
            "--preset",
            args.preset,
            "--num-scenes",
            str(args.num),
            "--width",
            w,
            "--height",
            h,
            "--spp",
            str(args.spp),
            "--seed",
            str(args.seed),
            "--out",
            str(out),
            "--quiet",
        ]
        subprocess.run(cmd, check=True)
        clipped, black, exposures, per_image = 0, 0, [], []
        total = 0
        for folder in sample_format.sample_folders(out):
            img = sample_format.read(folder, "left").astype(np.float64)
            lum = img @ np.array([0.2126, 0.7152, 0.0722])
            c, b = int((img >= CLIPPED).any(axis=2).sum()), int((lum < BLACK).sum())
            clipped, black, total = clipped + c, black + b, total + lum.size
            per_image.append((c / lum.size, b / lum.size))
            exposures.append(json.loads((folder / "meta.json").read_text()).get("exposure", 1.0))
    per = np.array(per_image)
    print(
        json.dumps(
            {
                "preset": args.preset,
                "samples": len(per_image),
                "size": args.size,
                "spp": args.spp,
                "clipped_share": clipped / total,
                "near_black_share": black / total,
                "clipped_share_p95_image": float(np.percentile(per[:, 0], 95)),
                "near_black_share_p95_image": float(np.percentile(per[:, 1], 95)),
                "exposure_min": float(np.min(exposures)),
                "exposure_median": float(np.median(exposures)),
                "exposure_max": float(np.max(exposures)),
                "definitions": f"clipped: any sRGB channel >= {CLIPPED}; near black: sRGB luminance < {BLACK}",
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
