"""Aimed generation (study.engine): the weight rule against a hand computation; the redraw rule against the
checkpoint's own bad-2; the aimed studies' arms fair.
(An aimed study killed mid-round and run again: tests/study/test_reproducible.py.)"""

import pytest
import yaml
from conftest import ROOT, TINY_TRAIN, small_model

from clearstereo.dataset.generate import generate
from clearstereo.study.config import load_study
from clearstereo.study.engine import DATA_SEED, PROBE_SEED, REDRAW_SEED, Rounds, level_errors, proportional, round_weights
from clearstereo.study.fairness import arm_counts
from clearstereo.study.run import Study
from clearstereo.training.readers import open_dataset


def test_the_weight_rule_is_the_hand_computation():
    # even generator weights: w = floor / K + (1 - floor) * e / sum(e)
    w = proportional({"a": 1.0, "b": 3.0}, floor=0.2)
    assert w == pytest.approx({"a": 0.1 + 0.8 * 0.25, "b": 0.1 + 0.8 * 0.75})
    # the generator's own weights b: shares b * e / sum(b * e) = (2, 3) / 5
    w = proportional({"a": 1.0, "b": 3.0}, floor=0.2, base={"a": 2.0, "b": 1.0})
    assert w == pytest.approx({"a": 0.1 + 0.8 * 0.4, "b": 0.1 + 0.8 * 0.6})
    # more error, more weight; the floor holds for a level the model gets right; weights sum to one
    w = proportional({"a": 0.0, "b": 1.0, "c": 5.0}, floor=0.3)
    assert w["a"] == pytest.approx(0.1) and w["a"] < w["b"] < w["c"] and sum(w.values()) == pytest.approx(1.0)
    assert proportional({"a": 0.0, "b": 0.0}, floor=0.5, base={"a": 3.0, "b": 1.0}) == pytest.approx({"a": 0.25 + 0.375, "b": 0.25 + 0.125})
    # a level the probe did not show takes the mean of those it did
    assert level_errors(["a", "b", "c"], {"a": 1.0, "c": 3.0, "x": 9.0}) == {"a": 1.0, "b": 2.0, "c": 3.0}

    class A:
        rule, floor = "proportional", 0.2

    probe = {"families": {"glassware": 3.0, "primitive": 1.0}, "materials": {"clear_glass": 2.0, "matte": 2.0}}
    base = {"families": {"glassware": 1.0, "primitive": 1.0}, "materials.clutter": {"clear_glass": 1.0, "matte": 3.0}}
    got = round_weights(A(), base, probe)
    assert got["families"] == pytest.approx({"glassware": 0.1 + 0.8 * 0.75, "primitive": 0.1 + 0.8 * 0.25})
    assert got["materials.clutter"] == pytest.approx({"clear_glass": 0.1 + 0.8 * 0.25, "matte": 0.1 + 0.8 * 0.75})
    A.rule = "uniform"
    assert round_weights(A(), base, probe) == base


def test_the_aimed_studies_read_and_their_arms_are_fair(tmp_path):
    for name, pairs, steps in (("study_aimed_tiny", 6, 4), ("study_aimed_cpu", 80 + 90, 300)):
        cfg, base = load_study(ROOT / "configs" / f"{name}.yaml")
        study = Study(cfg, base, tmp_path / name)
        study.datasets = {n: study.render_config(n) for n, e in cfg.data.items() if e.render is not None}
        counts = arm_counts(study)
        assert counts["aimed"] == counts["uniform"] and (counts["aimed"]["pairs"], counts["aimed"]["steps"]) == (pairs, steps)
        rules = {"uniform": "uniform", "aimed": "proportional"} | ({"redrawn": "redraw"} if name == "study_aimed_tiny" else {})
        assert {a.name: a.adaptive.rule for a in cfg.arms if a.adaptive} == rules and counts[
            "redrawn" if "redrawn" in rules else "aimed"
        ] == counts["uniform"]
        runs = {r.name: r for r in study.runs}
        for seed in cfg.seeds:  # the two arms' rounds draw their scenes from the same seeds, the probe from others
            u, a = Rounds(study, runs[f"uniform/seed{seed}"]), Rounds(study, runs[f"aimed/seed{seed}"])
            assert [u.seed(r, DATA_SEED) for r in range(2)] == [a.seed(r, DATA_SEED) for r in range(2)]
            assert a.seed(0, PROBE_SEED) != a.seed(0, DATA_SEED) != a.seed(1, DATA_SEED)


def _redraw_study(tmp_path, model, threshold: float):
    """One redraw arm (and its uniform control) of one round of 3 tiny pairs, screened by `model`."""
    rounds = {"rounds": 1, "pairs": 3, "steps": 1, "render": {"preset": "tiny", "seed": 5, "spp": 2}}
    study = {
        "seeds": [0],
        "train": TINY_TRAIN,
        "budget": {"steps": 1, "crop": [32, 64], "batch_size": 1, "train_iters": 2, "valid_iters": 2},
        "data": {"heldout": {"render": {"preset": "tiny", "num_scenes": 1, "seed": 9, "spp": 2}}},
        "arms": [
            {"name": "uniform", "init": str(model), "adaptive": {**rounds, "rule": "uniform"}},
            {"name": "redrawn", "init": str(model), "adaptive": {**rounds, "rule": "redraw", "threshold": threshold, "redraws": 2}},
        ],
        "control": "uniform",
        "evaluate": ["clearstereo=heldout"],
    }
    path = tmp_path / f"study_{threshold:g}.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    cfg, base = load_study(path)
    s = Study(cfg, base, tmp_path / f"out_{threshold:g}", progress=False)
    s.check()
    rounds = Rounds(s, next(r for r in s.runs if r.arm.name == "redrawn"))
    weights = rounds.base_weights()
    generate(rounds.folder(0) / "data", rounds.render_config(0, weights, DATA_SEED, 3), progress=False)
    return s, rounds, rounds.screen(0, weights)


def test_the_redraw_rule_draws_anew_the_pairs_the_checkpoint_fails_on(tmp_path):
    model = small_model(tmp_path / "m.pth")
    s, rounds, kept_all = _redraw_study(tmp_path, model, 100.0)  # nothing is above 100 %: the round keeps its pairs
    f = rounds.folder(0)
    assert [x["from"] for x in kept_all["slots"]] == ["data"] * 3 and kept_all["redrawn"] == 0
    for j in range(3):
        for name in ("left.png", "disp_left.pfm", "scene.json"):
            assert (f / "kept" / "scenes" / f"{j:06d}" / name).read_bytes() == (f / "data" / "scenes" / f"{j:06d}" / name).read_bytes()
    by_hand = {p["name"]: p["bad2"] for p in s.probe(model, f / "data", [])["samples"]}  # the checkpoint's bad-2, again
    first = [x["bad2"] for x in kept_all["slots"]]
    assert first == [by_hand[f"{j:06d}"] for j in range(3)] and len(set(first)) > 1

    middle = sorted(first)[1]  # the one worst pair above it: drawn anew, the others kept
    s, rounds, rec = _redraw_study(tmp_path, model, middle)
    f = rounds.folder(0)
    above = [j for j in range(3) if first[j] > middle]
    assert len(above) == 1 and rec["redrawn"] == 1 and rec["threshold"] == middle
    for j, slot in enumerate(rec["slots"]):
        assert (slot["from"] != "data") == (j in above)
        src = f / slot["from"] / "scenes" / f"{slot['index']:06d}"
        assert (f / "kept" / "scenes" / f"{j:06d}" / "left.png").read_bytes() == (src / "left.png").read_bytes()
    j = above[0]
    assert rec["slots"][j]["from"] == ("redraw2" if rec["attempts"][-1]["above"] and len(rec["attempts"]) == 2 else "redraw1")
    assert rec["attempts"][0] == {"attempt": 1, "above": 1}
    new = (f / "redraw1" / "scenes" / "000000" / "scene.json").read_text()
    assert new != (f / "data" / "scenes" / f"{j:06d}" / "scene.json").read_text()  # another scene, from its own seed
    assert rounds.seed(0, REDRAW_SEED, 1) not in (rounds.seed(0, REDRAW_SEED, 2), rounds.seed(0, DATA_SEED))
    assert rounds.data_specs(0) == [f"clearstereo={f / 'kept'}:1"]  # the round trains on what it kept
    assert rounds.screen(0, rounds.base_weights()) == rec  # written once: a rerun reads it back
    assert len(open_dataset("clearstereo", str(f / "kept"))) == 3
