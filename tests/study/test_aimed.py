"""Aimed generation (study.engine): the weight rule against a hand computation; the tiny aimed study's arms fair.
(An aimed study killed mid-round and run again: tests/study/test_reproducible.py.)"""

import pytest
from conftest import ROOT

from clearstereo.study.config import load_study
from clearstereo.study.engine import DATA_SEED, PROBE_SEED, Rounds, level_errors, proportional, round_weights
from clearstereo.study.fairness import arm_counts
from clearstereo.study.run import Study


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
        assert {a.name: a.adaptive.rule for a in cfg.arms if a.adaptive} == {"uniform": "uniform", "aimed": "proportional"}
        runs = {r.name: r for r in study.runs}
        for seed in cfg.seeds:  # the two arms' rounds draw their scenes from the same seeds, the probe from others
            u, a = Rounds(study, runs[f"uniform/seed{seed}"]), Rounds(study, runs[f"aimed/seed{seed}"])
            assert [u.seed(r, DATA_SEED) for r in range(2)] == [a.seed(r, DATA_SEED) for r in range(2)]
            assert a.seed(0, PROBE_SEED) != a.seed(0, DATA_SEED) != a.seed(1, DATA_SEED)
