"""What a study gives again: the tiny study (configs/study_tiny.yaml) run three times, each from nothing, in its own
process: twice as shipped (training on 2 threads, every core) and once with training on 1 thread in a process
pinned to one core (the renderer too). Compares every number of study.json (each run's every region and metric)
and each data set's content hash (clearstereo.provenance.data_hash: the rendered images and labels); then two
room pairs (the preset's sensor noise and OIDN denoising) rendered on every core and on one.

  python bench/reproducibility.py [--work DIR] [--study configs/study_tiny.yaml]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import record

ROOT = Path(__file__).resolve().parent.parent


def run_study(study: Path, out: Path, one_core: bool) -> dict:
    if out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, "-m", "clearstereo", "study", str(study), "--out", str(out), "--quiet"]

    def pin() -> None:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    subprocess.run(cmd, check=True, preexec_fn=pin if one_core else None, capture_output=True, text=True)
    return json.loads((out / "study.json").read_text())


def numbers(rec: dict) -> dict:
    """{(run, set, region, metric): value} of every finite number study.json holds for the runs."""
    out = {}
    for run in rec["runs"]:
        for r in run["results"]:
            for region, m in r["summary"].items():
                for k, v in m.items():
                    if isinstance(v, float) and math.isfinite(v):
                        out[(run["arm"], run["seed"], r["set"], region, k)] = v
    return out


def losses(rec: dict) -> dict:
    """{run: [training loss a step]} from each run's train.jsonl."""
    out = {}
    for run in rec["runs"]:
        log = Path(run["folder"]) / "train.jsonl"
        out[f"{run['arm']}/seed{run['seed']}"] = [json.loads(line)["loss"] for line in log.read_text().splitlines() if line.strip()]
    return out


def compare(name: str, a: dict, b: dict) -> dict:
    na, nb = numbers(a), numbers(b)
    worst = {"epe": 0.0, "bad": 0.0, "rmse": 0.0}
    whole = dict(worst)  # first/All: the whole image, where a few flipped pixels weigh least
    differing = 0
    for key, v in na.items():
        d = abs(v - nb[key])
        differing += d > 0
        kind = "bad" if key[-1].startswith("bad") else key[-1]
        if kind in worst:
            worst[kind] = max(worst[kind], d)
            if key[3] == "first/All":
                whole[kind] = max(whole[kind], d)
    la, lb = losses(a), losses(b)
    loss_first = max(abs(x[0] - y[0]) / abs(x[0]) for x, y in zip(la.values(), lb.values()))
    loss_last = max(abs(x[-1] - y[-1]) / abs(x[-1]) for x, y in zip(la.values(), lb.values()))
    data = {k: a["provenance"]["data"][k]["sha256"] == b["provenance"]["data"][k]["sha256"] for k in a["provenance"]["data"]}
    return {
        "name": name,
        "identical": na == nb and a["summary"] == b["summary"],
        "values": len(na),
        "values_differing": differing,
        "max_abs_difference": worst,
        "max_abs_difference_first_all": whole,
        "training_loss_relative_difference": {"first_step": loss_first, "last_step": loss_last},
        "data_identical": data,
    }


def room_data(work: Path) -> dict:
    """The room preset (sensor noise, OIDN denoising: what the tiny preset leaves out) rendered on every core and
    again on one: {"identical": the content hashes agree, "sha256": both}."""
    from clearstereo.provenance import data_hash

    hashes = {}
    for name, one_core in (("room_all_cores", False), ("room_one_core", True)):
        out = work / name
        if out.exists():
            shutil.rmtree(out)
        cmd = [sys.executable, "-m", "clearstereo", "render", "--preset", "room", "--num-scenes", "2", "--seed", "3",
               "--width", "128", "--height", "72", "--out", str(out), "--quiet"]  # fmt: skip

        def pin() -> None:
            os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

        subprocess.run(cmd, check=True, preexec_fn=pin if one_core else None, capture_output=True, text=True)
        hashes[name] = data_hash(out)["sha256"]
    return {"identical": len(set(hashes.values())) == 1, "sha256": hashes}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", type=Path, default=Path("/tmp/reproducibility"))
    ap.add_argument("--study", type=Path, default=ROOT / "configs" / "study_tiny.yaml")
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    one_thread = args.work / "study_1_thread.yaml"
    text = args.study.read_text()
    if "threads: 2" not in text:
        raise SystemExit(f"{args.study}: expected 'threads: 2' in its train config (the setting this bench halves)")
    one_thread.write_text(text.replace("threads: 2", "threads: 1"))
    first = run_study(args.study, args.work / "first", one_core=False)
    again = run_study(args.study, args.work / "again", one_core=False)
    single = run_study(one_thread, args.work / "one_thread", one_core=True)
    rows = [
        compare("again, the same machine and settings", first, again),
        compare("training on 1 thread, one core (against 2 threads, 2 cores)", first, single),
    ]
    room = room_data(args.work)
    print(
        record.dumps(
            {"study": str(args.study.resolve().relative_to(ROOT)), "comparisons": rows, "room_data_one_core": room},
            {k: v["path"] for k, v in first["provenance"]["data"].items()},
        )
    )


if __name__ == "__main__":
    main()
