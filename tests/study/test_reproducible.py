"""Where a number came from, and that it comes again: a study run twice from nothing, the second time killed in
the middle of an aimed arm's round and run again, gives the same numbers and the same data; study.json, study.md
and evaluate's results record the code, libraries, machine and data hashes."""

import json
import subprocess

import pytest
import yaml
from conftest import ROOT, TINY_TRAIN, kill_cli_when, run_cli

from clearstereo.provenance import data_hash, provenance
from clearstereo.study.run import run_study


def _study(tmp_path, tiny_dataset):
    """Two arms from random weights, one seed, 2 steps, 4 distinct pairs each: a control on the tiny set, and an
    aimed arm of two rounds of 2 new pairs and 1 step (its second round probes the first's checkpoint on 2 pairs
    and weights the families and materials by their error); a held-out set the study renders itself."""
    study = {
        "seeds": [0],
        "train": TINY_TRAIN,
        "budget": {"steps": 2, "crop": [32, 64], "batch_size": 1, "train_iters": 2, "valid_iters": 2},
        "data": {"tiny": {"path": str(tiny_dataset)}, "heldout": {"render": {"preset": "tiny", "num_scenes": 2, "seed": 5, "spp": 2}}},
        "arms": [
            {"name": "control", "data": ["clearstereo=tiny"]},
            {
                "name": "treatment",
                "adaptive": {"rounds": 2, "pairs": 2, "steps": 1, "probe": 2, "render": {"preset": "tiny", "seed": 5, "spp": 2}},
            },
        ],
        "control": "control",
        "evaluate": ["clearstereo=heldout"],
    }
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def test_the_same_study_twice_gives_identical_numbers_and_records_where_they_came_from(tmp_path, tiny_dataset):
    study = _study(tmp_path, tiny_dataset)
    first, again = tmp_path / "first", tmp_path / "again"
    assert run_study(study, first, progress=False)["report"] is not None
    # again, killed once the aimed arm's second round has its weights (before its pairs are rendered and trained)
    target = again / "runs" / "treatment" / "seed0" / "round1" / "weights.json"
    output = kill_cli_when(target, "study", study, "--out", again, "--quiet")
    assert target.exists() and not (again / "study.json").exists(), output
    res = run_cli("study", study, "--out", again, "--quiet")
    assert res.returncode == 0, res.stderr
    assert "train treatment/seed0 round 1" in res.stderr and "round 0" not in res.stderr  # round 0 kept as it was
    a, b = (json.loads((d / "study.json").read_text()) for d in (first, again))
    assert a["rounds"] == json.loads(json.dumps(b["rounds"]).replace(str(again), str(first)))  # weights and probe errors
    rounds = a["rounds"]["treatment"]["0"]
    assert [r["round"] for r in rounds] == [0, 1] and rounds[0]["probe_errors"] is None  # random weights: nothing to aim at
    fam = rounds[1]["weights"]["families"]
    assert rounds[1]["probe_errors"]["families"] and sum(fam.values()) == pytest.approx(1.0) and min(fam.values()) >= 0.2 / len(fam)
    assert (first / "plots" / "rounds_treatment.png").is_file() and "## treatment: rounds" in (first / "study.md").read_text()
    assert a["arms"]["treatment"]["pairs"] == a["arms"]["control"]["pairs"] == 4 and a["arms"]["treatment"]["steps"] == 2
    assert a["summary"] == b["summary"]  # bit-identical: json floats written and read back exactly

    def numbers(rec, out):  # every region and image of every run, the folder's name left out
        return json.dumps([r["results"] for r in rec["runs"]]).replace(str(out), "OUT")

    assert numbers(a, first) == numbers(b, again)
    data_a, data_b = a["provenance"]["data"], b["provenance"]["data"]
    assert set(data_a) == {"tiny", "heldout"}
    assert data_a["heldout"]["sha256"] == data_b["heldout"]["sha256"]  # rendered twice, the same bytes
    for k in (0, 1):  # and each round's pairs
        f = f"runs/treatment/seed0/round{k}/data"
        assert data_hash(first / f)["sha256"] == data_hash(again / f)["sha256"]
    assert data_a["heldout"]["config_sha256"] == [a["identity"]["data"]["heldout"]]  # what the samples say they are
    assert data_a["tiny"]["files"] > 0 and data_a["heldout"]["path"] == str(first / "data" / "heldout")

    code = a["provenance"]["code"]
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if (ROOT / ".git").exists() and head.returncode == 0:
        assert code["commit"] == head.stdout.strip() and isinstance(code["dirty"], bool)
    libs, machine = a["provenance"]["libraries"], a["provenance"]["machine"]
    assert libs["torch"] and libs["numpy"] and libs["mitsuba"] and machine["cpu"] and machine["torch_threads"] >= 1
    assert [r["evaluated_with"] for r in a["runs"]] == [
        {"commit": code["commit"], "dirty": code["dirty"], "cpu": machine["cpu"], "gpu": None}
    ] * 2
    md = (first / "study.md").read_text().splitlines()
    assert md[2].startswith("- code: clearstereo ") and md[3].startswith("- libraries: python ") and "torch" in md[3]
    assert md[4].startswith("- machine: ") and any(
        line.startswith("- data heldout: ") and data_a["heldout"]["sha256"][:16] in line for line in md
    )
    ev = json.loads((first / "evals" / "control" / "seed0.json").read_text())
    assert ev["provenance"]["data"]["clearstereo=heldout"]["sha256"] == data_a["heldout"]["sha256"]

    # evaluate --out records it too, for the sets it read
    ckpt = first / "runs" / "control" / "seed0" / "checkpoints" / "model_0000002.pth"
    res = run_cli("evaluate", "--checkpoint", ckpt, "--dataset", f"clearstereo={tiny_dataset}", "--out", tmp_path / "r.json", "--quiet")
    assert res.returncode == 0, res.stderr
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["provenance"]["data"][f"clearstereo={tiny_dataset}"]["sha256"] == data_a["tiny"]["sha256"]
    assert rec["provenance"]["code"]["commit"] == code["commit"] and rec["results"][0]["summary"]


def test_a_data_hash_is_the_samples_bytes_not_their_timings(tmp_path, tiny_dataset):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(tiny_dataset, copy)
    h = data_hash(tiny_dataset)
    assert data_hash(copy)["sha256"] == h["sha256"] and h["files"] > 0 and len(h["config_sha256"]) == 1
    meta = next(copy.glob("scenes/*/meta.json"))
    m = json.loads(meta.read_text())
    m["timings"] = {"backend_s": 123.0}  # a rendering of the same sample at another speed
    meta.write_text(json.dumps(m))
    (copy / "manifest.json").write_text("{}")  # counts and locks: not the data
    assert data_hash(copy)["sha256"] == h["sha256"]
    m["render_seed"] += 1
    meta.write_text(json.dumps(m))
    assert data_hash(copy)["sha256"] != h["sha256"]
    meta.write_text(json.dumps({**m, "render_seed": m["render_seed"] - 1}))
    left = next(copy.glob("scenes/*/left.png"))
    left.write_bytes(left.read_bytes() + b"\0")
    assert data_hash(copy)["sha256"] != h["sha256"]
    cache: dict = {}
    assert provenance({"a": copy}, cache)["data"]["a"]["sha256"] == provenance({"b": copy}, cache)["data"]["b"]["sha256"]
    assert len(cache) == 1  # hashed once


def test_a_data_hash_reads_a_file_again_only_when_it_changed(tmp_path, tiny_dataset, monkeypatch):
    """Each file's digest is cached by path, size and time, so recording a large dataset reads it once."""
    import os
    import shutil

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    copy = tmp_path / "copy"
    shutil.copytree(tiny_dataset, copy)
    old = 1_700_000_000  # older than the seconds a fresh file is not trusted
    for p in copy.rglob("*"):
        os.utime(p, (old, old))
    h = data_hash(copy)
    assert len(list((tmp_path / "cache").rglob("*.json"))) == 1
    left = next(copy.glob("scenes/*/left.png"))
    body = left.read_bytes()
    left.write_bytes(body[:-1] + bytes([body[-1] ^ 1]))  # same size, and the time put back: the cache cannot tell
    os.utime(left, (old, old))
    assert data_hash(copy)["sha256"] == h["sha256"]  # read from the cache, not the file
    os.utime(left, (old + 1, old + 1))  # a changed time: read again
    assert data_hash(copy)["sha256"] != h["sha256"]
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "nowhere"))
    (tmp_path / "nowhere").write_text("")  # a cache that cannot be written: hashed all the same
    assert data_hash(copy)["sha256"] != h["sha256"] and data_hash(tiny_dataset)["sha256"] == h["sha256"]
