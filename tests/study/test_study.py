"""`clearstereo study`: arms x seeds trained, evaluated and compared with a control; resumable, refusing a changed
study file, one line for bad input; the seed-spread rule on hand-computed numbers; the shipped study files."""

import json
import os
import subprocess
import sys

import layouts
import numpy as np
import pytest
import yaml
from conftest import ROOT, TINY_TRAIN, kill_cli_when, run_cli

from clearstereo.schema import differences, to_dict
from clearstereo.study.config import load_study
from clearstereo.study.fairness import arm_counts, compared
from clearstereo.study.report import compare, learning_curves, region_list
from clearstereo.study.run import Study, plan, shard_runs

BUDGET = {"steps": 2, "crop": [32, 64], "batch_size": 1, "train_iters": 2, "valid_iters": 2}


def write_study(path, **fields):
    path.write_text(yaml.safe_dump(fields, sort_keys=False))
    return path


def tiny_study(tmp_path, tiny_dataset, steps=2):
    """A pre-training arm of one seed, then a control and a treatment from it over two seeds; a held-out set it
    renders itself (the tiny preset, 2 pairs) and a Middlebury-layout folder."""
    mid = layouts.middlebury(tmp_path / "MiddEval3" / "trainingH", np.full((48, 64), 3.0, np.float32), np.random.default_rng(0))
    return write_study(
        tmp_path / "study.yaml",
        seeds=[0, 1],
        train=TINY_TRAIN,
        budget={**BUDGET, "steps": steps},
        data={
            "tiny": {"path": str(tiny_dataset)},
            "heldout": {"render": {"preset": "tiny", "num_scenes": 2, "seed": 3, "spp": 2}},
            "mid": {"path": str(mid)},
        },
        arms=[
            {"name": "pre", "data": ["clearstereo=tiny"], "seeds": [0], "steps": 1},
            {"name": "control", "init": "arm:pre", "data": ["clearstereo=tiny"]},
            {"name": "treatment", "init": "arm:pre", "data": ["clearstereo=tiny:0.5", "clearstereo-behind=tiny:0.5"], "set": ["lr=0.0001"]},
        ],
        control="control",
        evaluate=["clearstereo=heldout", "middlebury=mid"],
        limit=1,
    )


def _study_cmd(study, out):
    return [sys.executable, "-m", "clearstereo", "study", str(study), "--out", str(out), "--quiet"]


def test_a_study_writes_every_row_and_plot_and_continues_after_a_kill(tmp_path, tiny_dataset):
    study, out = tiny_study(tmp_path, tiny_dataset, steps=3), tmp_path / "out"
    # killed once the pre-training run is done and a control run has saved a checkpoint, then run again
    target = out / "runs" / "control" / "seed0" / "checkpoints" / "trainer_state.pt"
    output = kill_cli_when(target, "study", study, "--out", out, "--quiet")
    assert target.exists(), output
    pre_done = (out / "runs" / "pre" / "seed0" / "done.json").read_bytes()
    interrupted = not (out / "runs" / "control" / "seed0" / "done.json").exists()
    res = run_cli("study", study, "--out", out, "--quiet")
    assert res.returncode == 0, res.stderr
    assert (out / "runs" / "pre" / "seed0" / "done.json").read_bytes() == pre_done  # finished work is kept
    assert "train pre/seed0" not in res.stderr
    if interrupted:
        assert "train control/seed0: 3 steps from" in res.stderr and "(resuming)" in res.stderr
    for arm, seeds, steps in (("pre", [0], 1), ("control", [0, 1], 3), ("treatment", [0, 1], 3)):
        for seed in seeds:
            rows = [json.loads(x) for x in (out / "runs" / arm / f"seed{seed}" / "train.jsonl").read_text().splitlines()]
            assert [r["step"] for r in rows] == list(range(1, steps + 1))  # each step once, the resumed run too
    cfg = json.loads((out / "runs" / "treatment" / "seed1" / "config.json").read_text())
    assert cfg["init"].endswith("runs/pre/seed0/checkpoints/model_0000001.pth") and cfg["lr"] == 0.0001 and cfg["seed"] == 1
    assert cfg["augment"]["crop"] == [32, 64] and cfg["batch_size"] == 1 and cfg["data"][1].startswith("clearstereo-behind=")

    data = json.loads((out / "study.json").read_text())
    assert [(r["arm"], r["seed"]) for r in data["runs"]] == [("pre", 0), ("control", 0), ("control", 1), ("treatment", 0), ("treatment", 1)]
    ev = json.loads((out / "evals" / "treatment" / "seed1.json").read_text())["results"]
    assert [r["set"] for r in ev] == ["clearstereo=heldout", "middlebury=mid"] and all(len(r["per_image"]) == 1 for r in ev)
    s = data["summary"]
    assert set(s) == {"clearstereo=heldout", "middlebury=mid"} and list(s["middlebury=mid"]) == ["All"]
    for set_name, regions in s.items():
        for region, metrics in regions.items():
            for metric, e in metrics.items():
                values = {int(k): v for k, v in e["arms"]["treatment"]["values"].items()}
                per_run = {
                    seed: next(
                        r
                        for r in json.loads((out / "evals" / "treatment" / f"seed{seed}.json").read_text())["results"]
                        if r["set"] == set_name
                    )
                    for seed in (0, 1)
                }
                assert values == {seed: per_run[seed]["summary"][region][metric] for seed in (0, 1)}
                assert e["vs_control"]["treatment"]["delta"] == pytest.approx(e["arms"]["treatment"]["mean"] - e["arms"]["control"]["mean"])
                assert e["arms"]["pre"]["sd"] is None and "pre" in e["vs_control"]
    # fair arms: each arm's distinct pairs (the tiny set's 4, counted once under two labels), steps and draws; what
    # each run read, replayed from the stream (a run of 3 steps x batch 1 reads at most 3 of the 4)
    arms = data["arms"]
    assert {a: (arms[a]["pairs"], arms[a]["steps"], arms[a]["draws"]) for a in arms} == {
        "pre": (4, 1, 1),
        "control": (4, 3, 3),
        "treatment": (4, 3, 3),
    }
    assert all(1 <= r["pairs"] <= 3 and r["scenes"] == r["pairs"] for a in ("control", "treatment") for r in arms[a]["read_per_seed"])
    assert data["unequal"] == []
    md = (out / "study.md").read_text()
    assert "| pre (pre-training) |" in md and "| 4 (4) |" in md
    for set_name, regions in s.items():
        assert f"## {set_name}: epe" in md and f"## {set_name}: bad2" in md
        for region in regions:
            assert f"| {region} |" in md
    plots = sorted(p.name for p in (out / "plots").iterdir())
    assert plots == sorted(
        ["learning_curves.png", "errors_0_heldout_epe.png", "errors_0_heldout_bad2.png", "errors_1_mid_epe.png", "errors_1_mid_bad2.png"]
    )

    # the learning curves: a colour per arm, a line style per seed
    cfg, base = load_study(study)
    lines = {line.get_label(): line for line in learning_curves(Study(cfg, base, out)).axes[0].get_lines()}
    one, two = lines["control seed 0"], lines["control seed 1"]
    assert one.get_color() == two.get_color() != lines["treatment seed 0"].get_color()
    assert one.get_linestyle() != two.get_linestyle()

    # every final checkpoint is a checkpoint like any other
    ckpt = out / "runs" / "treatment" / "seed0" / "checkpoints" / "model_0000003.pth"
    res = run_cli("evaluate", "--checkpoint", ckpt, "--dataset", "middlebury=" + str(tmp_path / "MiddEval3" / "trainingH"), "--quiet")
    assert res.returncode == 0 and "| All | 1 |" in res.stdout, res.stderr
    res = run_cli("predict", "--checkpoint", ckpt, "--left", tmp_path / "MiddEval3/trainingH/Adiron/im0.png",
                  "--right", tmp_path / "MiddEval3/trainingH/Adiron/im1.png", "--out", tmp_path / "pred")  # fmt: skip
    assert res.returncode == 0, res.stderr

    # the same study file in the same folder again: nothing to do; a changed one is refused, naming the field
    res = run_cli("study", study, "--out", out, "--quiet")
    assert res.returncode == 0 and "train " not in res.stderr, res.stderr
    changed = yaml.safe_load(study.read_text())
    changed["budget"]["steps"] = 4
    changed["arms"][2]["set"] = ["lr=0.001"]
    write_study(study, **changed)
    before = (out / "study_config.json").read_bytes()
    res = run_cli("study", study, "--out", out, "--quiet")
    assert res.returncode == 2 and "arms" in res.stderr and "budget.steps" in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and (out / "study_config.json").read_bytes() == before


@pytest.mark.parametrize(
    "change, message",
    [
        (
            lambda d: d.update(arms=d["arms"] + [{"name": "x", "data": ["clearstereo=tiny"], "colour": 1}]),
            "arms[3]: unknown field 'colour'",
        ),
        (lambda d: d["data"].update(tiny={"path": "nowhere"}), "nowhere: no such folder"),
        (lambda d: d["arms"][1].update(init="missing.pth"), "arms.control.init: "),
        (lambda d: d["arms"][1].update(init="arm:nope"), "init 'arm:nope': no such arm"),
        (lambda d: d.update(control="nope"), "control: 'nope' is not an arm"),
        (lambda d: d["arms"][2].update(set=["steps=5"]), "steps is the study's to set"),
        (lambda d: d["arms"][1].update(seeds=[5]), None),  # fine: pre's single seed serves any seed
        (lambda d: d["arms"][0].update(seeds=[0, 1]) or d["arms"][1].update(seeds=[2]), "that arm runs seeds [0, 1], not [2]"),
        (lambda d: d["data"]["heldout"]["render"].update(spp=0), "data.heldout.render: spp: expected >= 1"),
        (lambda d: d["arms"][2].update(set=["lr=fast"]), "--set lr=fast: expected a number"),
        (lambda d: d["data"].update(unused={"path": "."}), "data.unused: no arm or evaluation uses it"),
    ],
)
def test_bad_study_files_are_one_line_before_anything_runs(tmp_path, tiny_dataset, change, message):
    study = tiny_study(tmp_path, tiny_dataset)
    d = yaml.safe_load(study.read_text())
    change(d)
    write_study(study, **d)
    if message is None:  # checked as the command would, without running it
        cfg, base = load_study(study)
        Study(cfg, base, tmp_path / "out").check()
        return
    res = run_cli("study", study, "--out", tmp_path / "out", "--quiet")
    assert res.returncode == 2 and message in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()  # nothing written


def test_seed_spread_rule_against_a_hand_computation():
    control = {0: 2.0, 1: 2.4, 2: 2.2}  # mean 2.2, sd 0.2
    treatment = {0: 1.5, 1: 1.9, 2: 1.6}  # mean 5/3, sd sqrt(((-1/6)^2 + (7/30)^2 + (-1/15)^2) / 2)
    c = compare(treatment, control)
    sd_t = np.sqrt(((1.5 - 5 / 3) ** 2 + (1.9 - 5 / 3) ** 2 + (1.6 - 5 / 3) ** 2) / 2)
    assert c["delta"] == pytest.approx(5 / 3 - 2.2) and c["spread"] == pytest.approx(max(0.2, sd_t)) and c["beyond_spread"]
    assert c["paired"]["mean"] == pytest.approx(-1.6 / 3) and c["paired"]["sd"] == pytest.approx(np.std([-0.5, -0.5, -0.6], ddof=1))
    near = compare({0: 2.1, 1: 2.5, 2: 2.3}, control)  # 0.1 lower than the control's spread 0.2: within the noise
    assert near["delta"] == pytest.approx(0.1) and not near["beyond_spread"]
    single = compare({0: 0.1}, control)  # one seed: no spread, never called beyond it
    assert single["spread"] is None and not single["beyond_spread"] and "paired" not in single
    assert region_list(["first/class3", "first/All", "behind/Trans", "Occ"], ["first/All", "first/*"]) == ["first/All", "first/class3"]


def test_runs_are_planned_after_their_init_and_shards_split_them(tmp_path, tiny_dataset):
    cfg, _ = load_study(tiny_study(tmp_path, tiny_dataset))
    runs = plan(cfg, tmp_path)
    assert [r.name for r in runs] == ["pre/seed0", "control/seed0", "control/seed1", "treatment/seed0", "treatment/seed1"]
    assert all(r.parent is runs[0] for r in runs[1:]) and runs[0].steps == 1 and runs[1].steps == 2
    shards = [shard_runs(runs, (i, 2)) for i in range(2)]
    assert sorted(r.name for s in shards for r in s) == sorted(r.name for r in runs) and not {r.name for r in shards[0]} & {
        r.name for r in shards[1]
    }


def test_unequal_arms_are_refused_naming_the_counts(tmp_path, tiny_dataset):
    """A treatment with more distinct pairs (or steps) than its control is one line naming both counts, exit 2,
    before anything is rendered or trained; --allow-unequal compares them anyway and says so."""
    extra = {"render": {"preset": "tiny", "num_scenes": 2, "seed": 4, "spp": 2}}
    arms = [
        {"name": "control", "data": ["clearstereo=tiny"]},
        {"name": "treatment", "data": ["clearstereo=tiny:0.5", "clearstereo=extra:0.5"]},
    ]
    study = write_study(
        tmp_path / "study.yaml",
        seeds=[0],
        train=TINY_TRAIN,
        budget=BUDGET,
        data={"tiny": {"path": str(tiny_dataset)}, "extra": extra},
        arms=arms,
        control="control",
        evaluate=["clearstereo=tiny"],
    )
    out = tmp_path / "out"
    res = run_cli("study", study, "--out", out, "--quiet")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    (line,) = res.stderr.strip().splitlines()
    assert "treatment and control (the control) are not comparable: distinct pairs 6 vs 4, steps 2 vs 2" in line
    assert "--allow-unequal" in line and not (out / "data").exists()
    # equal pairs, other steps: refused too
    arms[1] = {"name": "treatment", "data": ["clearstereo=tiny"], "steps": 3}
    d = yaml.safe_load(study.read_text())
    del d["data"]["extra"]
    write_study(study, **{**d, "arms": arms})
    res = run_cli("study", study, "--out", out, "--quiet")
    assert res.returncode == 2 and "distinct pairs 4 vs 4, steps 3 vs 2" in res.stderr
    cfg, base = load_study(study)
    s = Study(cfg, base, out, progress=False, allow_unequal=True)
    s.check()
    assert len(s.unequal) == 1 and "steps 3 vs 2" in s.unequal[0]


def test_the_shipped_study_files_read_and_plan(tmp_path, monkeypatch):
    shipped = [("study_tiny", 2, 4), ("study_glass_cpu", 3, 7), ("study_booster", 2, 6), ("study_glass_variety_cpu", 3, 7)]
    shipped += [("study_aimed_tiny", 4, 7), ("study_aimed_cpu", 3, 7), ("study_factors_cpu", 9, 25)]
    for name, arms, runs in shipped:
        cfg, base = load_study(ROOT / "configs" / f"{name}.yaml")
        assert len(cfg.arms) == arms and len(plan(cfg, tmp_path)) == runs
        if name != "study_booster":  # fair arms (the Booster study adds data by design: --allow-unequal)
            study = Study(cfg, base, tmp_path / name)
            study.datasets = {n: study.render_config(n) for n, e in cfg.data.items() if e.render is not None}
            counts = arm_counts(study)
            assert len({(counts[a.name]["pairs"], counts[a.name]["steps"]) for a in compared(cfg)}) == 1, counts
    # the factors study: each arm the default's rooms (same seed, count) with its one change
    cfg, base = load_study(ROOT / "configs" / "study_factors_cpu.yaml")
    study = Study(cfg, base, tmp_path / "factors")
    default, changed = study.render_config("glass_default"), {}
    for arm in cfg.arms[2:]:
        changed[arm.name] = differences(to_dict(default), to_dict(study.render_config(f"glass_{arm.name}")))
    assert changed == {
        "no_key": ["scene.lights.key"],
        "no_sensor": ["scene.camera.sensor.enabled"],
        "no_liquids": ["scene.objects.filled_prob"],
        "half_clutter": ["scene.objects.count"],
        "more_glass": ["scene.objects.glass_count"],
        "two_setups": ["illuminations", "num_scenes"],
        "round_glass": [f"scene.objects.families.{f}" for f in ("clear_plastic", "container", "glassware", "shaped_glass", "solid_glass")],
    }, changed
    cfg, _ = load_study(ROOT / "configs" / "study_glass_cpu.yaml")
    study = Study(cfg, ROOT / "configs", tmp_path)
    first, half = study.render_config("opaque"), study.render_config("opaque_40")  # the treatment's: the first 40 rooms
    assert (first.num_scenes, half.num_scenes, half.seed) == (80, 40, first.seed) and half.scene == first.scene
    cfg, _ = load_study(ROOT / "configs" / "study_glass_cpu.yaml")
    opaque = Study(cfg, ROOT / "configs", tmp_path).render_config("opaque")
    assert not {"container", "glassware"} & {k for k, v in opaque.scene.objects.families.items() if v > 0}
    assert opaque.scene.objects.glass_door_prob == 0 and opaque.scene.room.glazed_prob == 0 and opaque.scene.objects.glass_count == (0, 0)
    kitchen = Study(cfg, ROOT / "configs", tmp_path).render_config("kitchen")
    assert kitchen.preset == "blend" and kitchen.scene.world.blend == str(tmp_path / "worlds" / "kitchen.blend")
    monkeypatch.chdir(tmp_path)  # --out given relative to the shell's folder: the kitchen is found there, not beside configs/
    kitchen = Study(cfg, ROOT / "configs", "rel_out").render_config("kitchen")
    assert kitchen.scene.world.blend == str(tmp_path / "rel_out" / "worlds" / "kitchen.blend")
    # the variety study: its two glass sets alike but for the glass (seed, count, glass weight), held-out sets apart
    cfg, _ = load_study(ROOT / "configs" / "study_glass_variety_cpu.yaml")
    study = Study(cfg, ROOT / "configs", tmp_path)
    old, new = study.render_config("round_glass"), study.render_config("varied_glass")
    shaped = {"shaped_glass", "solid_glass", "clear_plastic"}
    assert (old.seed, old.num_scenes) == (new.seed, new.num_scenes) and old.scene.materials.marks_prob == 0
    assert not shaped & {k for k, v in old.scene.objects.families.items() if v > 0} and shaped <= set(new.scene.objects.families)
    glass = lambda c: sum(v for k, v in c.scene.objects.families.items() if k in shaped | {"container", "glassware"})  # noqa: E731
    assert glass(old) == pytest.approx(glass(new)) == pytest.approx(glass(study.render_config("heldout_new")))
    assert not {"container", "glassware"} & {k for k, v in study.render_config("heldout_new").scene.objects.families.items() if v > 0}


def test_the_booster_study_runs_to_the_table_on_fixture_folders(tmp_path):
    """configs/study_booster.yaml as shipped, its folders pointed at fixtures in each reader's published layout,
    its budget and renders shrunk to a CPU test: SceneFlow training, Booster and Middlebury evaluation, the table."""
    import torch

    from clearstereo.model.checkpoint import save_model
    from clearstereo.model.config import ModelConfig
    from clearstereo.model.stereo import StereoModel

    rng = np.random.default_rng(1)
    d = yaml.safe_load((ROOT / "configs" / "study_booster.yaml").read_text())
    disp = np.full((48, 64), 4.0, np.float32)
    cat = np.zeros((48, 64), np.uint8)
    cat[:, 32:] = 3
    layouts.sceneflow(tmp_path / "SceneFlow", disp, rng, splits=("TRAIN",), frames=2)
    layouts.booster(
        tmp_path / "Booster" / "train" / "balanced", np.full((192, 256), 16.0, np.float32), np.pad(cat, ((72, 72), (96, 96))), rng
    )
    layouts.middlebury(tmp_path / "MiddEval3" / "trainingH", disp, rng)
    torch.manual_seed(0)
    save_model(StereoModel(ModelConfig(mono_encoder=None, hidden_dims=(16, 16, 16), n_gru_layers=1)), tmp_path / "MGStereo.pth")
    d["data"]["sceneflow"]["path"] = str(tmp_path / "SceneFlow")
    d["data"]["booster"]["path"] = str(tmp_path / "Booster" / "train" / "balanced")
    d["data"]["middlebury"]["path"] = str(tmp_path / "MiddEval3" / "trainingH")
    d["data"]["generated"]["render"].update(preset="tiny", num_scenes=2, spp=2, scene={"width": 64, "height": 48})
    for arm in d["arms"]:
        arm["init"] = str(tmp_path / "MGStereo.pth")
    d.update(
        train={**TINY_TRAIN, "model": {"mono_encoder": None, "hidden_dims": [16, 16, 16], "n_gru_layers": 1}},
        budget=BUDGET,
        seeds=[0, 1],
        workers=1,
    )
    study = write_study(tmp_path / "study.yaml", **d)
    res = run_cli("study", study, "--out", tmp_path / "out", "--quiet", "--allow-unequal")  # it adds data by design
    assert res.returncode == 0, res.stderr
    md = (tmp_path / "out" / "study.md").read_text()
    assert "**unequal arms, compared anyway** (--allow-unequal): arms sceneflow_generated and sceneflow" in md
    for row in ("| All |", "| Trans |", "| NonTrans |", "| class0 |", "| class3 |"):
        assert row in md.split("## middlebury")[0]
    assert "## booster=booster: rmse" in md and "## middlebury=middlebury: epe" in md and "Δ sceneflow_generated" in md


def test_a_shard_waits_for_an_init_run_of_another_shard(tmp_path, tiny_dataset):
    """Shard 1/2 owns control/seed0, which starts from pre/seed0 (shard 0's): it waits, and goes on once it is there."""
    study, out = tiny_study(tmp_path, tiny_dataset), tmp_path / "out"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    one = subprocess.Popen([*_study_cmd(study, out), "--shard", "1/2"], cwd=ROOT, stderr=subprocess.PIPE, text=True, env=env)
    zero = subprocess.run([*_study_cmd(study, out), "--shard", "0/2"], cwd=ROOT, capture_output=True, text=True, env=env)
    assert zero.returncode == 0, zero.stderr
    _, err = one.communicate(timeout=400)
    assert one.returncode == 0, err
    assert (out / "study.md").is_file() and (out / "runs" / "control" / "seed0" / "done.json").is_file()
    assert "train pre/seed0" in zero.stderr and "train pre/seed0" not in err and "train control/seed0" in err
