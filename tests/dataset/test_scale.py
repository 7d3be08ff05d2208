"""Datasets at scale: a run costs in proportion to its own work (the manifest counts what it wrote, its start
trusts what the manifest counts), `check` spreads over processes and shards, the reader indexes from the manifest."""

import json
import shutil

import pytest
from conftest import run_cli

from clearstereo.dataset import check as check_module
from clearstereo.dataset.config import load_config
from clearstereo.dataset.generate import generate
from clearstereo.dataset.manifest import _recount
from clearstereo.fileio import read_json
from clearstereo.sample_format import COUNTED, counted_indices

TINY = ["--preset", "tiny", "--spp", "2", "--width", "24", "--height", "16", "--quiet"]


def tiny_cfg(n, seed=4):
    return load_config("tiny", None, [], spp=2, width=24, height=16, num_scenes=n, seed=seed)


def test_a_grow_reads_only_its_new_samples_and_counts_as_a_recount_would(tmp_path, monkeypatch):
    out = tmp_path / "ds"
    generate(out, tiny_cfg(5), progress=False)
    reads = []
    real = check_module._read_checked
    monkeypatch.setattr(check_module, "_read_checked", lambda folder: reads.append(folder.name) or real(folder))
    s = generate(out, tiny_cfg(6), progress=False)
    assert s["rendered"] == 1 and s["present"] == 6
    assert set(reads) <= {"000005"}  # neither the start nor the end read one of the five counted samples
    grown = read_json(out / "manifest.json")
    assert counted_indices(grown) == set(range(6))
    recounted = dict(grown)
    _recount(out, recounted)
    for k in ("samples_present", "object_families", "material_templates", "material_classes"):
        assert grown[k] == recounted[k], k


def test_a_killed_runs_uncounted_samples_are_read_and_counted(tmp_path):
    """A sample renamed into place by a run killed before its manifest update is whole but not counted: the next
    run reads it (it may be a half-done copy of another dataset), finds it whole, and counts it."""
    out = tmp_path / "ds"
    generate(out, tiny_cfg(3), progress=False)
    m = read_json(out / "manifest.json")
    del m[COUNTED]  # as an older version wrote it: recounted once, then kept
    (out / "manifest.json").write_text(json.dumps(m))
    for i in range(3):  # and a sample as an older version wrote it: no storage or labels in its meta.json
        meta = read_json(out / "scenes" / f"{i:06d}" / "meta.json")
        (out / "scenes" / f"{i:06d}" / "meta.json").write_text(
            json.dumps({k: v for k, v in meta.items() if k not in ("storage", "labels")})
        )
    from clearstereo.training.readers import ClearStereo

    old = ClearStereo(out, label="layers")  # indexed folder by folder, read with every label
    assert len(old) == 3 and old[2]["layers"].shape[1:] == old[2]["disp"].shape
    assert run_cli("check", out, "--quiet").returncode == 0
    s = generate(out, tiny_cfg(3), progress=False)
    assert s["rendered"] == 0 and s["present"] == 3
    assert counted_indices(read_json(out / "manifest.json")) == {0, 1, 2}


def test_check_in_shards_and_workers_says_what_one_pass_says(tmp_path):
    out = tmp_path / "ds"
    assert run_cli("render", *TINY, "--num-scenes", 6, "--seed", 3, "--out", out).returncode == 0
    shutil.rmtree(out / "scenes" / "000004")
    (out / "scenes" / "000001" / "calib.json").write_text("{}")
    whole = run_cli("check", out, "--quiet")
    two = run_cli("check", out, "--quiet", "--workers", 2)
    assert whole.returncode == two.returncode == 1 and whole.stdout == two.stdout
    assert "BAD 000001" in whole.stdout and "missing (first: 000004)" in whole.stdout
    shards = [run_cli("check", out, "--quiet", "--shard", f"{i}/2") for i in range(2)]
    assert shards[0].returncode == 1 and "BAD 000001" not in shards[0].stdout and "1 of 3 of shard 0/2 samples missing" in shards[0].stdout
    assert shards[1].returncode == 1 and "BAD 000001" in shards[1].stdout and "missing" not in shards[1].stdout
    assert "2 of 2 samples of shard 0/2 good" in shards[0].stdout and "2 of 3 samples of shard 1/2 good" in shards[1].stdout
    # a shard's repair mends its own samples only, and counts them as a run's end does
    res = run_cli("check", out, "--repair", "--quiet", "--shard", "1/2")
    assert res.returncode == 0 and "repaired 1 samples: 000001" in res.stdout, res.stdout + res.stderr
    assert run_cli("check", out, "--quiet").returncode == 1  # 000004 is shard 0's
    res = run_cli("check", out, "--repair", "--quiet", "--shard", "0/2")
    assert "repaired 1 samples: 000004" in res.stdout and res.returncode == 0, res.stdout + res.stderr
    assert run_cli("check", out, "--quiet").returncode == 0
    assert read_json(out / "manifest.json")["samples_present"] == 6


def test_overwrite_is_refused_in_a_shard(tmp_path):
    res = run_cli("render", *TINY, "--num-scenes", 2, "--out", tmp_path / "ds", "--overwrite", "--shard", "0/2")
    assert res.returncode == 2 and "--overwrite with shard 0/2" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize("workers", [0])
def test_check_workers_must_be_positive(tmp_path, workers, tiny_dataset):
    res = run_cli("check", tiny_dataset, "--workers", workers)
    assert res.returncode == 2 and "--workers: expected >= 1, got 0" in res.stderr
