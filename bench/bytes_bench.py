"""What a pair costs on disk, each storage: the samples of standard datasets written again as `--storage compact`
writes them (the same writer, sample_format.write) and checked to decode to the same bits. Prints one JSON object:
per image size the mean bytes a pair of each file and in all, standard and compact, with and without the
optional labels (render --labels none).

Usage: python bench/bytes_bench.py DATASET [DATASET ...]     (datasets rendered with the default storage)
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
from pathlib import Path

import numpy as np
import record

from clearstereo import sample_format
from clearstereo.sample_format import BY_KEY, FILES, OPTIONAL_LABELS, file_name


def same_bits(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_bits(a[k], b[k]) for k in a)
    return a.dtype == b.dtype and a.shape == b.shape and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("datasets", nargs="+")
    args = ap.parse_args()
    sizes = collections.defaultdict(lambda: {"pairs": 0, "standard": collections.Counter(), "compact": collections.Counter()})
    for root in args.datasets:
        for folder in sample_format.sample_folders(root):
            meta = sample_format.read(folder, "meta")
            if sample_format.stored(meta) != ("standard", OPTIONAL_LABELS):
                sys.exit(f"{folder}: not a standard sample with every label")
            s = sample_format.load(folder)
            row = sizes[f"{s['left'].shape[1]}x{s['left'].shape[0]}"]
            row["pairs"] += 1
            with tempfile.TemporaryDirectory() as tmp:
                for f in FILES:
                    value = s[f.key]
                    if f.key == "disp_left_layers":
                        value = (value["disp"], value["class"], value["instance"])
                    sample_format.write(tmp, f.key, value, "compact")
                    row["standard"][f.key] += (folder / f.name).stat().st_size
                    row["compact"][f.key] += (Path(tmp) / file_name(f.key, "compact")).stat().st_size
                back = sample_format.load(tmp, [f.key for f in FILES if f.format not in ("json",)])
                bad = [k for k, v in back.items() if not same_bits(v, s[k])]
                if bad:
                    sys.exit(f"{folder}: compact {', '.join(bad)} decode to other bits")
    out = {}
    for size, row in sorted(sizes.items()):
        n = row["pairs"]
        entry = {"pairs": n}
        for storage in ("standard", "compact"):
            per = {k: round(v / n / 1e6, 3) for k, v in row[storage].items()}
            lean = sum(v for k, v in per.items() if BY_KEY[k].optional is None)
            entry[storage] = {"MB_per_pair": round(sum(per.values()), 3), "MB_per_pair_labels_none": round(lean, 3), "files_MB": per}
        entry["compact_over_standard"] = round(entry["compact"]["MB_per_pair"] / entry["standard"]["MB_per_pair"], 3)
        out[size] = entry
    print(record.dumps(out, {d: d for d in args.datasets}))


if __name__ == "__main__":
    main()
