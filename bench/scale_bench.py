"""What a dataset's size costs: datasets of 1,000 / 10,000 / 100,000 samples built from hard links of a few
real samples (each its own meta.json, so every sample is a true sample of its index), and the time of what a
user runs on them. Prints one JSON object: per size the seconds of grow-by-one (a `render` that adds one sample),
check (all of it with --workers, or one shard of a cluster's array above --full-max), stats, the repair of one
damaged sample, and the training reader's start-up (from the manifest's index of counted samples, and by
looking at every folder as it does for a dataset without that record), with the growth exponent
of each between the smallest and the largest size measured.

Usage: python bench/scale_bench.py [--sizes 1000,10000,100000] [--sources 4] [--size 160x90] [--full-max 1000]
       [--work /tmp/scale] [--code DIR (a checkout whose clearstereo the timed commands import: an A/B)]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import record

from clearstereo.dataset.manifest import add_counts, empty_counts, sample_tally
from clearstereo.fileio import read_json, write_json
from clearstereo.sample_format import sample_dir


def render_sources(work: Path, k: int, size: str, env: dict) -> tuple[Path, list[str]]:
    w, h = size.split("x")
    args = ["--preset", "room", "--spp", "4", "--width", w, "--height", h, "--seed", "0"]
    src = work / "sources"
    if not (src / "manifest.json").is_file() or read_json(src / "manifest.json").get("samples_present") != k:
        subprocess.run(
            [sys.executable, "-m", "clearstereo", "render", *args, "--num-scenes", str(k), "--out", str(src), "--quiet"],
            check=True,
            env=env,
        )
    return src, args


def build(src: Path, k: int, n: int, out: Path) -> float:
    """An n-sample dataset of hard links to the k sources (sample i holds source i % k's files and its own
    meta.json, index i), its manifest counting every sample as a run would have."""
    t = time.perf_counter()
    shutil.rmtree(out, ignore_errors=True)
    (out / "scenes").mkdir(parents=True)
    sources = [sample_dir(src, j) for j in range(k)]
    files = [sorted(p.name for p in s.iterdir() if p.is_file() and p.name != "meta.json") for s in sources]
    metas = [read_json(s / "meta.json") for s in sources]
    tallies = [sample_tally(read_json(s / "scene.json")) for s in sources]
    for i in range(n):
        j, d = i % k, sample_dir(out, i)
        d.mkdir()
        for name in files[j]:
            os.link(sources[j] / name, d / name)
        for sub in ("illuminations",):
            if (sources[j] / sub).is_dir():
                shutil.copytree(sources[j] / sub, d / sub, copy_function=os.link)
        (d / "meta.json").write_text(json.dumps({**metas[j], "index": i, "seed_entropy": [metas[j]["dataset_seed"], i]}))
    manifest = read_json(src / "manifest.json")
    manifest.update({"num_scenes": n, "config": {**manifest["config"], "num_scenes": n}})
    add_counts(empty_counts(manifest), {i: tallies[i % k] for i in range(n)}, set(range(n)))
    write_json(out / "manifest.json", manifest)
    os.sync()  # the links and files on disk before anything is timed (their write-back would be timed with it)
    return time.perf_counter() - t


def timed(cmd: list[str], env: dict) -> float:
    t = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if res.returncode not in (0, 1):  # check exits 1 on a bad sample (the repair case damages one on purpose)
        raise SystemExit(f"{' '.join(cmd)} failed:\n{res.stderr[-2000:]}")
    return time.perf_counter() - t


def reader_startup(root: Path, env: dict) -> float:
    """Seconds to construct the training reader (its index of items) in a fresh process, imports excluded."""
    code = (
        "import time; from clearstereo.training.readers import ClearStereo; t = time.perf_counter(); "
        f"ds = ClearStereo({str(root)!r}); print(time.perf_counter() - t, len(ds))"
    )
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(res.stdout.split()[0])


def exponent(rows: list[dict], key: str) -> float | None:
    pts = [(r["samples"], r[key]) for r in rows if r.get(key)]
    if len(pts) < 2:
        return None
    (n0, t0), (n1, t1) = pts[0], pts[-1]
    return round(math.log(t1 / t0) / math.log(n1 / n0), 3)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument("--sources", type=int, default=4, help="real samples rendered to link from")
    ap.add_argument("--size", default="160x90")
    ap.add_argument("--full-max", type=int, default=1000, help="above this size, check and repair one shard of 100, and skip stats")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", default="/tmp/scale_bench")
    ap.add_argument("--grow-only", action="store_true", help="only build and grow by one (for an A/B with an older checkout)")
    ap.add_argument("--code", help="a checkout (or pip --target folder) whose clearstereo the timed commands run")
    args = ap.parse_args()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, **({"PYTHONPATH": args.code} if args.code else {}))
    cli = [sys.executable, "-m", "clearstereo"]
    src, render_args = render_sources(work, args.sources, args.size, env)  # by the timed checkout: its manifest
    rows = []
    for n in [int(s) for s in args.sizes.split(",")]:
        out = work / f"ds{n}"
        row = {"samples": n, "build_s": round(build(src, args.sources, n, out), 2)}
        grow = [*cli, "render", *render_args, "--num-scenes", str(n + 1), "--out", str(out), "--quiet"]
        if args.grow_only:
            row["grow_by_one_s"] = round(timed(grow, env), 2)
            rows.append(row)
            print(json.dumps(row), file=sys.stderr)
            shutil.rmtree(out)
            continue
        row["reader_startup_s"] = round(reader_startup(out, env), 3)
        manifest = read_json(out / "manifest.json")  # the same without the manifest's record: each folder looked at
        write_json(out / "manifest.json", {k: v for k, v in manifest.items() if k != "samples_counted"})
        row["reader_folder_scan_s"] = round(reader_startup(out, env), 3)
        write_json(out / "manifest.json", manifest)
        row["grow_by_one_s"] = round(timed(grow, env), 2)
        grow[grow.index("--num-scenes") + 1] = str(n + 2)
        row["grow_by_one_again_s"] = round(timed(grow, env), 2)
        if n <= args.full_max:
            row["check_s"] = round(timed([*cli, "check", str(out), "--workers", str(args.workers)], env), 2)
            row["stats_s"] = round(timed([*cli, "stats", str(out), "--out", str(work / "stats")], env), 2)
        else:
            row["check_shard_of_100_s"] = round(
                timed([*cli, "check", str(out), "--workers", str(args.workers), "--shard", "7/100"], env), 2
            )
        damaged = sample_dir(out, 7) / "disp_left.pfm"
        data = damaged.read_bytes()
        damaged.unlink()  # a hard link: write the damage to a file of its own
        damaged.write_bytes(data[: len(data) // 2])
        shard = [] if n <= args.full_max else ["--shard", "7/100"]
        row["repair_one_s"] = round(timed([*cli, "check", str(out), "--repair", "--workers", str(args.workers), *shard, "--quiet"], env), 2)
        for key in ("check_s", "check_shard_of_100_s"):
            if key in row:
                checked = n // 100 if key.startswith("check_shard") else n
                row["check_ms_per_sample"] = round(1000 * row[key] / checked, 2)
        rows.append(row)
        print(json.dumps(row), file=sys.stderr)
        shutil.rmtree(out)
    keys = ("grow_by_one_s", "grow_by_one_again_s", "check_s", "stats_s", "repair_one_s", "reader_startup_s", "reader_folder_scan_s")
    growth = {k: exponent(rows, k) for k in keys}
    print(record.dumps({"size": args.size, "sources": args.sources, "workers": args.workers, "rows": rows, "growth_exponent": growth}))


if __name__ == "__main__":
    main()
