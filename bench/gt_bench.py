"""The ground truth's speed and its bytes: N scenes of a preset at one size, each computed --reps times in turn.
Per scene the wall and CPU time (all threads, Embree's among them) of each repetition, the triangle count and a
hash of every array of `GroundTruth`; so the same command in two checkouts, run one after the other, is an A/B
of speed and a proof of byte identity (this shared machine's speed drifts between hours: alternate the two a few
times and compare within one hour). The first computation, apart, includes loading (on a fresh install:
compiling) the kernels. Prints one JSON object.
Usage: python bench/gt_bench.py [--preset room] [--size 960x540] [--scenes 4] [--reps 2] [--seed 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import time

import numpy as np
import record

from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.schema import from_dict


def labels_hash(gt) -> str:
    h = hashlib.sha256()
    for field in dataclasses.fields(gt):
        a = getattr(gt, field.name)
        h.update(f"{field.name}:{a.dtype}:{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="room")
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    cfg = from_dict(SceneConfig, {**preset(args.preset), "width": w, "height": h})
    scenes = [scene_rand(sample_seed(args.seed, i), cfg) for i in range(args.scenes)]
    meshes = [s.world_meshes() for s in scenes]
    t = time.perf_counter()
    compute_ground_truth(scenes[0], meshes[0])
    first = time.perf_counter() - t
    rows = [{"triangles": sum(len(m.faces) for m in ms), "wall_s": [], "cpu_s": []} for ms in meshes]
    for _ in range(args.reps):
        for row, s, ms in zip(rows, scenes, meshes):  # scene by scene in turn, so a drift falls on all
            t, c = time.perf_counter(), time.process_time()
            gt = compute_ground_truth(s, ms)
            row["wall_s"].append(round(time.perf_counter() - t, 4))
            row["cpu_s"].append(round(time.process_time() - c, 4))
            row["labels_sha256"] = labels_hash(gt)
    wall = [np.mean(r["wall_s"]) for r in rows]
    cpu = [np.mean(r["cpu_s"]) for r in rows]
    out = {
        "preset": args.preset,
        "size": args.size,
        "seed": args.seed,
        "first_call_s": round(first, 3),
        "wall_s_mean": round(float(np.mean(wall)), 4),
        "cpu_s_mean": round(float(np.mean(cpu)), 4),
        "scenes": rows,
    }
    print(record.dumps(out))


if __name__ == "__main__":
    main()
