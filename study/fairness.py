"""Fair arms: how many distinct pairs and scenes each arm trains on and the steps it takes, counted before anything
runs, and a comparison whose arms differ in either refused. A treatment that draws from 80 distinct rooms against a
control of 40 measures the amount of data as much as its kind.

An arm's pairs are the distinct items of its data sets (a data set named twice, or under two labels, counts once;
a sample rendered with K lighting set-ups is K pairs of one scene). Pre-training arms (an arm another starts from)
are reported, not compared. After training, `drawn` counts what each run actually read: the mixture stream is a
function of (seed, position), so the pairs a run's steps x batch positions read are known exactly.
"""

from __future__ import annotations

import logging

import numpy as np

from clearstereo.study.config import StudyError, init_arm
from clearstereo.training.config import split_spec

log = logging.getLogger("clearstereo.study")


def compared(cfg) -> list:
    """The arms a study compares: all but those another arm starts from (pre-training)."""
    parents = {init_arm(a) for a in cfg.arms}
    return [a for a in cfg.arms if a.name not in parents]


def _size(study, kind: str, name: str) -> tuple[int, int]:
    """(pairs, scenes) of a data set, before it is rendered where the study renders it."""
    from clearstereo.training.readers import open_dataset

    entry = study.cfg.data.get(name)
    if entry is not None and entry.render is not None:
        dcfg = study.datasets[name]
        return dcfg.num_scenes * dcfg.illuminations, dcfg.num_scenes
    if entry is not None and entry.real is not None:
        return 1, 1
    items = [item.name for item in open_dataset(kind, str(study.data_root(name))).items]
    return len(items), len({n.split("/")[0] for n in items})


def arm_counts(study) -> dict[str, dict]:
    """{arm: {"pairs", "scenes", "steps", "draws"}}: draws = steps x batch (positions read, repeats included)."""
    sizes: dict[str, tuple[int, int]] = {}
    out = {}
    for arm in study.cfg.arms:
        kinds = {split_spec(s)[1]: split_spec(s)[0] for s in arm.data}
        names = list(kinds)
        for n in names:
            if n not in sizes:
                sizes[n] = _size(study, kinds[n], n)
        run = next(r for r in study.runs if r.arm is arm)
        batch = study.train_config(run).batch_size
        a = arm.adaptive
        rounds = a.rounds * a.pairs if a is not None else 0  # every round's new pairs (a probe trains nothing)
        out[arm.name] = {
            "pairs": sum(sizes[n][0] for n in names) + rounds,
            "scenes": sum(sizes[n][1] for n in names) + rounds,
            "steps": run.steps,
            "draws": run.steps * batch,
        }
    return out


def check_fair(study, counts: dict[str, dict], allow_unequal: bool = False) -> list[str]:
    """One line per compared arm whose distinct pairs or steps differ from the control's: raised as a StudyError
    (the first), or logged as warnings and returned with `allow_unequal`."""
    cfg = study.cfg
    c = counts[cfg.control]
    problems = []
    for arm in compared(cfg):
        a = counts[arm.name]
        if arm.name == cfg.control or (a["pairs"], a["steps"]) == (c["pairs"], c["steps"]):
            continue
        problems.append(
            f"arms {arm.name} and {cfg.control} (the control) are not comparable: distinct pairs {a['pairs']} vs {c['pairs']}, "
            f"steps {a['steps']} vs {c['steps']} (a difference would measure the amount of data or training as well as its kind)"
        )
    if problems and not allow_unequal:
        raise StudyError(problems[0] + ": give them equal pairs and steps, or run with --allow-unequal to compare anyway")
    for p in problems:
        log.warning("%s; compared anyway (--allow-unequal)", p)
    return problems


def drawn(study, run) -> dict:
    """{"pairs", "scenes"}: the distinct pairs and scenes `run` read in its steps (from its data as rendered)."""
    from clearstereo.training.mix import drawn as stream_drawn
    from clearstereo.training.mix import parse_spec
    from clearstereo.training.readers import open_dataset

    pairs = set()
    for r in range(run.arm.adaptive.rounds if run.arm.adaptive else 1):  # an adaptive run: each round's stream
        tcfg = study.train_config(run, r)
        specs = [parse_spec(s) for s in tcfg.data]
        names = [[item.name for item in open_dataset(s.kind, s.root).items] for s in specs]
        seen = stream_drawn([s.weight for s in specs], [len(n) for n in names], tcfg.seed, tcfg.steps * tcfg.batch_size)
        roots = [str(s.root) for s in specs]  # the same folder under two labels is the same pairs
        pairs |= {(roots[k], names[k][i]) for k, i in seen}
    return {"pairs": len(pairs), "scenes": len({(r, n.split("/")[0]) for r, n in pairs})}


def mean_drawn(per_run: list[dict]) -> dict:
    return {k: float(np.mean([d[k] for d in per_run])) for k in ("pairs", "scenes")}
