"""Real (tiny) training on a rendered clearstereo dataset: loss goes down, checkpoints, resume, DDP, stages."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch
from conftest import ROOT, evaluate_cli, run_cli, train_args, train_cli

TINY = ROOT / "configs" / "tiny.yaml"


def losses(run):
    return [json.loads(line)["loss"] for line in (run / "train.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def tiny_run(tiny_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    res = run_cli(
        "train", "--config", TINY, "--data", f"clearstereo={tiny_dataset}", "--val", f"clearstereo={tiny_dataset}", "--out", out, "--quiet"
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return out


def test_forty_steps_reduce_the_loss(tiny_run, tiny_dataset):
    values = losses(tiny_run)
    assert len(values) == 40
    first, last = sum(values[:5]) / 5, sum(values[-5:]) / 5
    assert last < 0.8 * first, (first, last)
    rows = [json.loads(line) for line in (tiny_run / "train.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(1, 41)) and all("data_time" in r and "epe" in r for r in rows)
    assert list((tiny_run / "tb").iterdir()), "no TensorBoard files"
    val = [json.loads(line) for line in (tiny_run / "val.jsonl").read_text().splitlines()]
    assert [v["step"] for v in val] == [20, 40] and f"clearstereo={tiny_dataset}/epe" in val[0]


def test_checkpoint_loads_and_is_official_layout(tiny_run, tiny_dataset, tmp_path):
    from clearstereo.model.checkpoint import load_model

    ckpt = tiny_run / "checkpoints" / "model_0000040.pth"
    model = load_model(ckpt)
    assert model.cfg.mono_encoder == "vits" and list(model.cfg.hidden_dims) == [64, 64, 64]
    raw = torch.load(ckpt, weights_only=True)
    assert all(k.startswith("module.") for k in raw if not k.startswith("clearstereo."))
    state = torch.load(tiny_run / "checkpoints" / "trainer_state.pt", weights_only=True)
    assert state["step"] == 40 and state["model_file"] == "model_0000040.pth"
    res = evaluate_cli(ckpt, tiny_dataset, tmp_path / "r.json", tmp_path / "pred")
    assert res.returncode == 0, res.stderr[-2000:]
    results = json.loads((tmp_path / "r.json").read_text())["results"][0]
    assert "| first/All |" in res.stdout and "| behind/Trans |" in res.stdout
    epe = results["summary"]["first/All"]["epe"]
    assert f"{epe:.2f}" in res.stdout  # the table and the JSON agree
    per = [r["first/All"]["epe"] for r in results["per_image"]]
    assert abs(sum(per) / len(per) - epe) < 1e-9
    assert len(list((tmp_path / "pred" / "clearstereo").glob("*.pfm"))) == 4


def _train_cmd(data, out, *extra):
    sets = ("checkpoint_every=4", "deterministic=true", "val_every=1000")
    return [sys.executable, "-m", "clearstereo", *train_args(data, out, *(a for v in sets for a in ("--set", v)), *extra, steps=10)]


def test_resume_after_kill_gives_the_same_losses(tiny_dataset, tmp_path):
    ref = tmp_path / "ref"
    subprocess.run(_train_cmd(tiny_dataset, ref), cwd=ROOT, check=True, capture_output=True)
    killed = tmp_path / "killed"
    proc = subprocess.Popen(_train_cmd(tiny_dataset, killed), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = killed / "train.jsonl"
    deadline = time.time() + 300
    while time.time() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 6):
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert len(log.read_text().splitlines()) < 10, "the kill should land mid-run"
    res = subprocess.run(_train_cmd(tiny_dataset, killed, "--resume"), cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr[-2000:]
    a, b = losses(ref), losses(killed)
    assert len(b) == 10
    # Same data, RNG, optimizer and scheduler state: the losses agree to float noise (oneDNN kernels may round
    # differently for freshly loaded weights: up to 3e-5 relative seen two steps after a resume). A wrong data
    # position, RNG or optimizer state changes them by far more than this.
    assert b == pytest.approx(a, rel=1e-3)


def test_torchrun_two_processes_on_cpu(tiny_dataset, tmp_path):
    out = tmp_path / "ddp"
    torchrun = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_port", "29517", "-m", "clearstereo"]
    cmd = [*torchrun, *train_args(tiny_dataset, out, "--set", "threads=1", "--set", "val_every=1000", steps=3)]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert res.returncode == 0, res.stderr[-3000:]
    assert len(losses(out)) == 3
    assert (out / "checkpoints" / "model_0000003.pth").is_file()


def _one_step(tiny_dataset, tmp_path, stage, init):
    out = tmp_path / stage
    res = train_cli(tiny_dataset, out, "--stage", stage, "--init", init, "--set", "val_every=1000")
    assert res.returncode == 0, res.stderr[-2000:]
    from clearstereo.model.checkpoint import read_state_dict

    return read_state_dict(out / "checkpoints" / "model_0000001.pth")[0]


def test_stage_freezing(tiny_run, tiny_dataset, tmp_path):
    from clearstereo.model.checkpoint import read_state_dict

    init = tiny_run / "checkpoints" / "model_0000040.pth"
    before = read_state_dict(init)[0]
    changed = lambda after: {k for k in before if not torch.equal(before[k], after[k])}  # noqa: E731
    reg = changed(_one_step(tiny_dataset, tmp_path, "registration", init))
    assert reg and all(k.startswith("refinement.mono_params_estimate.") for k in reg)
    ilf = changed(_one_step(tiny_dataset, tmp_path, "ilf", init))
    assert ilf and not any(k.startswith("refinement.") for k in ilf)
    assert not any(k.startswith("cnet.depth_anything.") for k in ilf | reg)
    fusion = changed(_one_step(tiny_dataset, tmp_path, "fusion", init))
    assert fusion and all(k.startswith("refinement.") for k in fusion)


def test_non_finite_loss_stops_with_a_saved_state(tiny_dataset, tmp_path):
    out = tmp_path / "nan"
    res = train_cli(tiny_dataset, out, "--set", "lr=1e30", "--set", "val_every=1000", steps=6)
    assert res.returncode == 1
    assert "non-finite loss" in res.stderr and "Traceback" not in res.stderr
    assert (out / "checkpoints" / "trainer_state.pt").is_file()


def test_train_user_errors(tmp_path):
    res = run_cli("train", "--config", TINY, "--data", f"booster={tmp_path / 'nothing'}", "--out", tmp_path / "o", "--quiet")
    assert res.returncode == 2 and "no such folder" in res.stderr and "Traceback" not in res.stderr
    res = run_cli("train", "--config", TINY, "--data", "clearstereo", "--out", tmp_path / "o", "--quiet")
    assert res.returncode == 2 and "KIND=PATH" in res.stderr
    res = run_cli("train", "--config", TINY, "--set", "stage=warp", "--data", "x=y", "--out", tmp_path / "o", "--quiet")
    assert res.returncode == 2 and "stage" in res.stderr


def test_train_device_amp_and_compile_flags(tiny_dataset, tmp_path):
    """--device cuda on a machine without one is one line, exit 2, nothing trained; --device cpu --amp bf16
    trains and records the settings in the run's config."""
    import json

    res = train_cli(tiny_dataset, tmp_path / "gpu", "--device", "cuda")
    assert res.returncode == 2 and "Traceback" not in res.stderr and "--device cuda: no CUDA device" in res.stderr, res.stderr
    res = train_cli(tiny_dataset, tmp_path / "cpu", "--device", "cpu", "--amp", "bf16", "--set", "val_every=1000")
    assert res.returncode == 0, res.stderr
    cfg = json.loads(next((tmp_path / "cpu").glob("*config*.json")).read_text())
    assert (cfg["device"], cfg["amp"], cfg["compile"]) == ("cpu", "bf16", False)
