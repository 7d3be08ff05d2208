"""Nothing lost: runs are kept, datasets grow and heal, shards and workers are safe, records tell the truth."""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, run_cli

TINY = ["--preset", "tiny", "--spp", "4", "--quiet"]
PY = [sys.executable, "-m", "clearstereo"]


def files_of(folder: Path, skip=()) -> dict:
    return {
        str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name not in skip
    }


def test_a_killed_training_run_is_not_replaced_by_the_same_command(tiny_dataset, tmp_path):
    out = tmp_path / "run"
    cmd = [
        *PY,
        "train",
        "--config",
        str(ROOT / "configs/tiny.yaml"),
        "--data",
        f"clearstereo={tiny_dataset}",
        "--steps",
        "400",
        "--set",
        "checkpoint_every=2",  # a checkpoint soon: the kill lands on a run that has saved one
        "--out",
        str(out),
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "checkpoints" / "trainer_state.pt").exists():
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = files_of(out)
    assert any(k.startswith("checkpoints/model_") for k in before)
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2 and "holds a run" in res.stderr and "--resume" in res.stderr, res.stderr
    assert files_of(out) == before
    res = subprocess.run([*cmd, "--steps", "2", "--overwrite"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    rows = (out / "train.jsonl").read_text().splitlines()
    assert [json.loads(r)["step"] for r in rows] == [1, 2] and not (out / "checkpoints" / "model_0000020.pth").exists()


def test_a_dataset_grows_without_touching_its_samples(tmp_path):
    out = tmp_path / "ds"
    assert run_cli("render", *TINY, "--out", out, "--num-scenes", 4, "--seed", 2).returncode == 0
    before = {i: files_of(out / "scenes" / f"{i:06d}") for i in range(4)}
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 6, "--seed", 2)
    assert res.returncode == 0, res.stderr
    assert "rendered 2 samples" in res.stderr and "6 of 6 present" in res.stderr
    for i in range(4):
        assert files_of(out / "scenes" / f"{i:06d}") == before[i]  # bytes and mtimes
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["num_scenes"] == 6 and manifest["samples_present"] == 6 and manifest["config"]["num_scenes"] == 6
    # a dataset grown in two steps equals one rendered in one go
    whole = tmp_path / "whole"
    assert run_cli("render", *TINY, "--out", whole, "--num-scenes", 6, "--seed", 2).returncode == 0
    for i in range(6):
        a = files_of(out / "scenes" / f"{i:06d}", skip=("meta.json",))
        b = files_of(whole / "scenes" / f"{i:06d}", skip=("meta.json",))
        assert {k: v[0] for k, v in a.items()} == {k: v[0] for k, v in b.items()}


@pytest.mark.parametrize("damage", ["truncate_pfm", "corrupt_png", "junk_scene", "empty_meta", "delete_sample"])
def test_check_repair_restores_a_damaged_sample_byte_identically(tiny_dataset, tmp_path, damage):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    folder = out / "scenes" / "000002"
    want = {k: v[0] for k, v in files_of(folder, skip=("meta.json",)).items()}
    if damage == "truncate_pfm":
        data = (folder / "disp_left.pfm").read_bytes()
        (folder / "disp_left.pfm").write_bytes(data[: len(data) // 2])
    elif damage == "corrupt_png":
        data = bytearray((folder / "left.png").read_bytes())
        data[60:90] = b"\0" * 30
        (folder / "left.png").write_bytes(bytes(data))
    elif damage == "junk_scene":
        (folder / "scene.json").write_text('{"objects": "none"}')
    elif damage == "empty_meta":
        (folder / "meta.json").write_text("")
    else:
        shutil.rmtree(folder)
    res = run_cli("check", out)
    assert res.returncode == 1 and ("BAD 000002" in res.stdout or "missing (first: 000002)" in res.stdout), res.stdout
    # a damaged sample is never complete (a resume renders it again when it was not counted; check --repair always)
    from clearstereo.dataset.manifest import is_complete

    assert not is_complete(folder)
    res = run_cli("check", out, "--repair", "--quiet")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "repaired 1 samples: 000002" in res.stdout
    assert {k: v[0] for k, v in files_of(folder, skip=("meta.json",)).items()} == want


def test_six_shards_finishing_together_leave_a_true_manifest(tmp_path):
    """Six rounds of six shards started at once: the manifest counts every sample every time (each round is six
    processes racing for the manifest lock; six keep the suite within its time)."""
    args = ["render", "--preset", "tiny", "--spp", "1", "--width", "16", "--height", "12", "--num-scenes", "6", "--seed", "1", "--quiet"]
    wrong = []
    for r in range(6):
        out = tmp_path / f"round{r}"
        procs = [
            subprocess.Popen([*PY, *args, "--out", str(out), "--shard", f"{i}/6"], cwd=ROOT, stderr=subprocess.PIPE, text=True)
            for i in range(6)
        ]
        errors = [p.communicate()[1] for p in procs]
        assert all(p.returncode == 0 for p in procs), errors
        manifest = json.loads((out / "manifest.json").read_text())
        if manifest["samples_present"] != 6:
            wrong.append((r, manifest["samples_present"]))
        shutil.rmtree(out / "scenes")  # keep the disk small; the manifest was read
    assert not wrong, wrong


def test_check_compares_the_manifest_with_the_disk(tiny_dataset, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["samples_present"] = 3
    (out / "manifest.json").write_text(json.dumps(manifest))
    res = run_cli("check", out)
    assert res.returncode == 1 and "records 3 samples present, 4 complete ones are on disk" in res.stdout
    assert run_cli("check", out, "--repair", "--quiet").returncode == 0  # the repair recounts


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_workers_die_with_their_parent(tmp_path):
    out = tmp_path / "ds"
    proc = subprocess.Popen(
        [*PY, "render", *TINY, "--out", str(out), "--num-scenes", "60", "--workers", "2"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    kids: list[int] = []
    while time.time() < deadline and not list((out / "scenes").glob("0*")):
        kids = _children(proc.pid) or kids
        time.sleep(0.1)
    kids = _children(proc.pid) or kids
    assert len(kids) >= 2, kids
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.2)
    assert not [k for k in kids if _alive(k)]
    assert len(list((out / "scenes").glob("0*"))) < 60


def test_resuming_with_another_renderer_is_refused_and_mixtures_are_reported(tiny_dataset, tmp_path):
    out = tmp_path / "ds"
    shutil.copytree(tiny_dataset, out)
    manifest = json.loads((out / "manifest.json").read_text())
    used = manifest["renderer"]["variant"]
    other = "scalar_rgb" if used != "scalar_rgb" else "llvm_ad_rgb"
    manifest["renderer"]["variant"] = other
    (out / "manifest.json").write_text(json.dumps(manifest))
    before = files_of(out)
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 5, "--seed", 7, "--spp", 8)
    assert res.returncode == 2 and f"rendered with mitsuba {other}, this run would use mitsuba {used}" in res.stderr, res.stderr
    assert files_of(out) == before
    meta = json.loads((out / "scenes/000001/meta.json").read_text())
    meta["renderer"]["variant"] = other
    (out / "scenes/000001/meta.json").write_text(json.dumps(meta))
    res = run_cli("check", out)
    assert "NOTE: the samples were rendered differently" in res.stdout and f"mitsuba {other} (1)" in res.stdout


def test_records_say_what_was_used(tiny_dataset):
    manifest = json.loads((tiny_dataset / "manifest.json").read_text())
    meta = json.loads((tiny_dataset / "scenes/000000/meta.json").read_text())
    assert meta["renderer"]["variant"] == manifest["renderer"]["variant"] in ("llvm_ad_rgb", "scalar_rgb", "cuda_ad_rgb")
    assert meta["renderer"]["spp"] == 8
    for key in ("adaptive", "device", "threads"):  # Blender-only options are neither taken nor recorded
        assert manifest["config"][key] is None and key not in meta["renderer"]
    assert manifest["config"]["denoise"] is None and meta["renderer"]["denoise"] is False


def test_config_paths_resolve_against_the_config_file(tmp_path):
    import trimesh

    (tmp_path / "project" / "meshes").mkdir(parents=True)
    trimesh.creation.box().export(tmp_path / "project" / "meshes" / "box.obj")
    (tmp_path / "project" / "mats.yaml").write_text("brick_red: {kind: diffuse, color: [0.6, 0.1, 0.1]}\n")
    cfg = tmp_path / "project" / "data.yaml"
    cfg.write_text(
        "preset: tiny\nnum_scenes: 1\nspp: 2\nscene:\n  objects: {families: {mesh: 1}, mesh_dir: meshes, count: [1, 1]}\n"
        "  materials: {library: [mats.yaml], clutter: {brick_red: 1}}\n"
    )
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    res = subprocess.run([*PY, "render", "--config", str(cfg), "--out", "ds", "--quiet"], cwd=elsewhere, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    scene = json.loads((elsewhere / "ds/scenes/000000/scene.json").read_text())
    assert any(k.endswith("_brick_red") for k in scene["materials"])


def test_full_disk_is_one_line_and_keeps_what_was_complete(tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a small tmpfs here (needs root and mount rights)")
    try:
        res = run_cli(
            "render",
            "--preset",
            "tiny",
            "--spp",
            "2",
            "--width",
            "96",
            "--height",
            "64",
            "--num-scenes",
            "40",
            "--seed",
            "1",
            "--out",
            mnt / "ds",
            "--quiet",
        )
        assert res.returncode == 2 and "no space left on the device" in res.stderr and "Traceback" not in res.stderr, res.stderr
        lines = res.stderr.strip().splitlines()  # progress logs may precede it; the error is one line, the last
        assert [ln for ln in lines if ln.startswith("clearstereo: error:")] == lines[-1:], res.stderr
        good = [p for p in (mnt / "ds" / "scenes").glob("0*")]
        from clearstereo.dataset.check import quick_problems

        assert good and all(not quick_problems(p) for p in good)
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_the_ground_truth_beside_the_renderer_writes_the_same_sample(tmp_path):
    """dataset.sample computes and writes the ground truth in a thread beside the renderer: the files are those
    of the ground truth computed before it, and the timings say what it cost and what it added."""
    from clearstereo.dataset.sample import render_sample
    from clearstereo.render.backends import make_backend
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    scene = scene_rand(sample_seed(0, 1), from_dict(SceneConfig, {**preset("room"), "width": 48, "height": 27}))
    be = make_backend("mitsuba", spp=2)
    beside = render_sample(tmp_path / "a" / "000000", scene, be, 3, {})
    before = render_sample(tmp_path / "b" / "000000", scene, be, 3, {}, ground_truth="before")
    a, b = (files_of(tmp_path / k / "000000", skip=("meta.json",)) for k in "ab")
    assert {k: v[0] for k, v in a.items()} == {k: v[0] for k, v in b.items()} and "disp_left_layers.exr" in a
    assert beside["ground_truth_s"] > 0 and before["ground_truth_wait_s"] >= before["ground_truth_s"]
    # a bench's measure of what the ground truth costs: the same images, no labels
    render_sample(tmp_path / "c" / "000000", scene, be, 3, {}, ground_truth="skip")
    c = files_of(tmp_path / "c" / "000000", skip=("meta.json",))
    assert "disp_left.pfm" not in c and "left.png" in c and all(a[k][0] == v[0] for k, v in c.items())


def test_a_run_killed_inside_an_overwrite_keeps_the_sample_it_was_replacing(tmp_path):
    """--overwrite swaps a sample out (.old-) before the new one goes in: killed between the two renames, the
    next run puts the old one back instead of rendering it again; swapped-out and half-written leftovers of
    samples in place are removed (they were never cleaned)."""
    out = tmp_path / "ds"
    assert run_cli("render", *TINY, "--out", out, "--num-scenes", 3).returncode == 0
    scenes = out / "scenes"
    before = files_of(scenes / "000000")
    os.rename(scenes / "000000", scenes / ".old-000000-host-123")  # killed after the first rename
    shutil.copytree(scenes / "000001", scenes / ".old-000001-host-124")  # killed before removing the old one
    shutil.copytree(scenes / "000002", scenes / ".tmp-000002-host-125")
    res = run_cli("render", *TINY, "--out", out, "--num-scenes", 3)
    assert res.returncode == 0 and "0 to render" in res.stderr, res.stderr
    assert files_of(scenes / "000000") == before
    assert sorted(p.name for p in scenes.iterdir()) == ["000000", "000001", "000002"]
