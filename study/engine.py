"""Aimed generation: an adaptive arm's run is rounds of (probe, weights, render, fine-tune).

Round r of run ARM/seedS, in runs/ARM/seedS/roundR/:
  probe/          `probe` pairs rendered from the generator's own weights with the probe's seeds (proportional
                  rule only): what the current checkpoint (the arm's init for round 0) gets wrong
  probe.json      its error split by the factors the generator controls: per family and per material template
                  (mean over the probe images of the EPE over the first-surface pixels of that level), and per
                  sample the glass share, the distance, the clutter count and the lights, for splitting by them
  weights.json    the round's weights (the rule below), written before the round's pairs are rendered
  data/           the round's `pairs` pairs, rendered from the generator with those weights
  redraw<A>/, kept/, screen.json   (redraw rule only) the pairs the current checkpoint fails on (bad-2 above the
                  threshold) drawn anew, attempt A of `redraws`, with seeds of their own; kept/ the round's pairs
                  after it (each slot's last draw), what the round trains on; screen.json each slot's draws
  checkpoints/, train.jsonl, ...   the fine-tuning run: `steps` steps on every round's data so far, from the
                  previous round's final checkpoint
Each file is written whole and renamed, and every random choice is seeded from (the generator's seed, the arm's
rounds, the study seed, the round): a killed run redoes only what it had not finished and ends with the numbers
of a run straight through.

The proportional rule, per factor (families; materials: each role's templates apart), over the K levels the
generator draws (weight b_k > 0): w_k = floor / K + (1 - floor) * b_k e_k / sum_j b_j e_j, with e_k the level's
probe error (a level the probe did not show takes the mean of those it did): the generator's own mix, moved
towards what the model gets wrong. Weights sum to one, more error gets more weight, and no level falls below
floor / K. The redraw rule is FoundationStereo's curation (its data set's samples with bad-2 above 60 % under its
own model drawn again, two rounds): the generator's weights and the round's pairs as the uniform arm has them,
then each pair whose bad-2 under the current checkpoint is above `threshold` drawn anew, up to `redraws` times,
the last draw kept so that every round still holds `pairs` pairs. The uniform rule keeps the generator's
weights and pairs: the fair control, with the same pairs, steps and scene seeds.
"""

from __future__ import annotations

import copy
import logging
import shutil
from pathlib import Path

import numpy as np

from clearstereo.fileio import read_json, write_json
from clearstereo.schema import SchemaError
from clearstereo.study.config import StudyError

log = logging.getLogger("clearstereo.study")
PROBE_SEED, DATA_SEED, REDRAW_SEED = 1, 2, 3  # the probe's, the round's pairs and their redraws draw apart


def round_checkpoint(run_folder: Path, r: int, steps: int) -> Path:
    """Round r's final checkpoint in an adaptive run's folder."""
    return run_folder / f"round{r}" / "checkpoints" / f"model_{steps:07d}.pth"


def proportional(errors: dict[str, float], floor: float, base: dict[str, float] | None = None) -> dict[str, float]:
    """The rule: {level: error} (and the generator's own weights, default even) -> {level: weight}, summing to
    one, each >= floor / K: w_k = floor / K + (1 - floor) * b_k e_k / sum_j b_j e_j."""
    if not errors:
        return {}
    b = np.array([float((base or {}).get(k, 1.0)) for k in errors])
    e = b * np.array([max(0.0, float(v)) for v in errors.values()])
    k = len(e)
    share = e / e.sum() if e.sum() > 0 else b / b.sum()
    return {name: float(floor / k + (1.0 - floor) * s) for name, s in zip(errors, share)}


def level_errors(levels: list[str], measured: dict[str, float]) -> dict[str, float]:
    """Each drawn level's error; one the probe did not show takes the mean of those it did."""
    seen = [measured[k] for k in levels if k in measured]
    fill = float(np.mean(seen)) if seen else 1.0
    return {k: float(measured.get(k, fill)) for k in levels}


def generator_weights(dcfg, factors: list[str]) -> dict[str, dict[str, float]]:
    """The generator's weights the rule may set: {"families": {...}, "materials.ROLE": {...}} (levels > 0)."""
    from dataclasses import fields

    out = {}
    if "families" in factors:
        out["families"] = {k: w for k, w in dcfg.scene.objects.families.items() if w > 0}
    if "materials" in factors:
        m = dcfg.scene.materials
        for f in fields(m):
            v = getattr(m, f.name)
            if isinstance(v, dict) and len([w for w in v.values() if w > 0]) > 1:  # a role of one template has no choice
                out[f"materials.{f.name}"] = {k: w for k, w in v.items() if w > 0}
    return out


def set_weights(mapping: dict, weights: dict[str, dict[str, float]]) -> dict:
    """The generator's mapping with these weights (each factor's levels replaced as a whole)."""
    out = copy.deepcopy(mapping)
    scene = out.setdefault("scene", {})
    for factor, w in weights.items():
        if factor == "families":
            scene.setdefault("objects", {})["families"] = dict(w)
        else:
            scene.setdefault("materials", {})[factor.partition(".")[2]] = dict(w)
    return out


def probe_errors(model, root: Path, device, iters: int, families: list[str]) -> dict:
    """The model on a probe set: EPE on the first surface split by family (of the object each pixel sees) and by
    material template; per sample its factors. Per-level values are means over the images that show the level."""
    from clearstereo import sample_format
    from clearstereo.model.inference import predict_disparity
    from clearstereo.training.readers import open_dataset

    ds = open_dataset("clearstereo", str(root), illuminations="first")
    per: dict[str, dict[str, list[float]]] = {"families": {}, "materials": {}}
    samples = []
    for i in range(len(ds)):
        s = ds[i]
        folder = ds.items[i].paths["dir"]
        pred = predict_disparity(model, s["left"], s["right"], iters, device)
        gt, valid = s["disp_first"], s["disp_first"] > 0
        err = np.abs(pred.astype(np.float64) - gt)
        scene = read_json(folder / "scene.json")
        of_object = np.array(["none"] + [o.get("family", "none") for o in scene["objects"]])  # by instance id + 1
        instance = sample_format.read(folder, "instance_left").astype(np.int64)
        fam = of_object[np.minimum(instance, len(of_object) - 1)]
        names = s["material_names"]
        for level in np.unique(fam[valid]):
            per["families"].setdefault(str(level), []).append(float(err[valid & (fam == level)].mean()))
        for mid in np.unique(s["material"][valid]):
            if int(mid) in names:
                per["materials"].setdefault(names[int(mid)], []).append(float(err[valid & (s["material"] == mid)].mean()))
        drawn = [o for o in scene["objects"] if o.get("family") in families]
        samples.append(
            {
                "name": ds.items[i].name,
                "epe": float(err[valid].mean()) if valid.any() else None,
                "bad2": float((err[valid] > 2).mean() * 100) if valid.any() else None,
                "glass_share": float((s["cls"][valid] == 3).mean()) if valid.any() else 0.0,
                "distance_m": float(np.median(scene["rig"]["fx"] * scene["rig"]["baseline"] / gt[valid])) if valid.any() else None,
                "clutter": len(drawn),
                "lights": len(scene.get("lights", [])),
            }
        )
    return {
        "families": {k: float(np.mean(v)) for k, v in sorted(per["families"].items())},
        "materials": {k: float(np.mean(v)) for k, v in sorted(per["materials"].items())},
        "samples": samples,
    }


def round_weights(adaptive, base_weights: dict, probe: dict | None) -> dict[str, dict[str, float]]:
    """The round's weights: the generator's (uniform and redraw rules, or no probe), else the proportional rule
    per factor."""
    if adaptive.rule != "proportional" or probe is None:
        return base_weights
    out = {}
    for factor, levels in base_weights.items():
        measured = probe["families"] if factor == "families" else probe["materials"]
        out[factor] = proportional(level_errors(list(levels), measured), adaptive.floor, levels)
    return out


class Rounds:
    """One adaptive run's rounds, in its folder; `study` renders, trains and evaluates as for every run."""

    def __init__(self, study, run):
        self.study, self.run, self.a = study, run, run.arm.adaptive

    def folder(self, r: int) -> Path:
        return self.run.folder / f"round{r}"

    def done(self, r: int) -> Path:
        return self.folder(r) / "done.json"

    def checkpoint(self, r: int) -> Path:
        return round_checkpoint(self.run.folder, r, self.a.steps)

    def seed(self, r: int, part: int, attempt: int = 0) -> int:
        """A render seed per (generator seed, study seed, round, probe, data or redraw attempt): the same in every
        arm of the study, so the aimed and the uniform arm draw their rounds' scenes from the same seeds."""
        base = int(self.a.render.get("seed", 0))
        key = [base, self.run.seed, r, part] + ([attempt] if attempt else [])
        return int(np.random.default_rng(key).integers(2**31 - 1))

    def render_config(self, r: int, weights: dict | None, part: int, num: int, attempt: int = 0):
        from clearstereo.dataset.config import load_config

        mapping = set_weights(self.a.render, weights) if weights else copy.deepcopy(self.a.render)
        mapping.update(seed=self.seed(r, part, attempt), num_scenes=num)
        try:
            return load_config(mapping=mapping, sets=self.a.set, where=f"arms.{self.run.arm.name}.adaptive.render", base=self.study.base)
        except SchemaError as e:
            raise StudyError(str(e)) from None

    def base_weights(self) -> dict:
        return generator_weights(self.render_config(0, None, DATA_SEED, self.a.pairs), self.a.factors)

    def data_specs(self, r: int) -> list[str]:
        """Round r trains on every round's data so far (the redraw rule: what each round kept), an equal share
        each, beside the arm's own data."""
        w = self.a.weight / (r + 1)
        name = "kept" if self.a.rule == "redraw" else "data"
        return [f"clearstereo={self.folder(k) / name}:{w:.6g}" for k in range(r + 1)]

    def run_all(self, train_round) -> None:
        from clearstereo.dataset.generate import generate

        base = self.base_weights()
        for r in range(self.a.rounds):
            if self.done(r).is_file():
                continue
            f = self.folder(r)
            wfile = f / "weights.json"
            if not wfile.is_file():
                probe = None
                if self.a.rule == "proportional":
                    pcfg = self.render_config(r, None, PROBE_SEED, self.a.probe)
                    generate(f / "probe", pcfg, progress=self.study.progress)
                    pfile = f / "probe.json"
                    if not pfile.is_file():
                        init = self.checkpoint(r - 1) if r else self.study.init_checkpoint(self.run)
                        if init is not None:  # from random weights the first round has nothing to aim at
                            write_json(pfile, self.study.probe(init, f / "probe", list(pcfg.scene.objects.families)))
                    probe = read_json(pfile) if pfile.is_file() else None
                weights = round_weights(self.a, base, probe)
                write_json(wfile, {"round": r, "rule": self.a.rule, "weights": weights, "probe_errors": _probe_summary(probe)})
                log.info("%s round %d: weights %s", self.run.name, r, _short(weights))
            weights = read_json(wfile)["weights"]
            generate(f / "data", self.render_config(r, weights, DATA_SEED, self.a.pairs), progress=self.study.progress)
            if self.a.rule == "redraw":
                self.screen(r, weights)
            train_round(r)
            write_json(self.done(r), {"round": r, "checkpoint": str(self.checkpoint(r))})

    def screen(self, r: int, weights: dict) -> dict:
        """The redraw rule on round r's pairs: each slot's pair drawn anew while the current checkpoint's bad-2 on
        it is above the threshold (at most `redraws` times); kept/ the slots' last draws, screen.json the record.
        Without a checkpoint to screen with (an arm from random weights, round 0), the round keeps its pairs."""
        from clearstereo.dataset.generate import generate

        f = self.folder(r)
        sfile = f / "screen.json"
        if sfile.is_file():
            return read_json(sfile)
        checkpoint = self.checkpoint(r - 1) if r else self.study.init_checkpoint(self.run)
        families = list(self.render_config(r, weights, DATA_SEED, self.a.pairs).scene.objects.families)
        slots = [{"from": "data", "index": i, "bad2": None} for i in range(self.a.pairs)]
        attempts = []
        if checkpoint is not None:
            self._score(slots, range(self.a.pairs), checkpoint, f / "data", families)
            for attempt in range(1, self.a.redraws + 1):
                above = [j for j, s in enumerate(slots) if s["bad2"] is not None and s["bad2"] > self.a.threshold]
                attempts.append({"attempt": attempt, "above": len(above)})
                if not above:
                    break
                root = f / f"redraw{attempt}"
                generate(root, self.render_config(r, weights, REDRAW_SEED, len(above), attempt), progress=self.study.progress)
                for k, j in enumerate(above):
                    slots[j] = {"from": root.name, "index": k, "bad2": None}
                self._score(slots, above, checkpoint, root, families)
        kept, tmp = f / "kept", f / ".kept.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        for j, s in enumerate(slots):  # copies, renamed whole: the reader lists kept/scenes/ as it lists any dataset's
            shutil.copytree(f / s["from"] / "scenes" / f"{s['index']:06d}", tmp / "scenes" / f"{j:06d}")
        shutil.rmtree(kept, ignore_errors=True)
        tmp.rename(kept)
        first = attempts[0]["above"] if attempts else 0
        record = {"round": r, "threshold": self.a.threshold, "redrawn": first, "attempts": attempts, "slots": slots}
        write_json(sfile, record)
        log.info("%s round %d: %d of %d pairs above bad-2 %g %% drawn anew", self.run.name, r, first, self.a.pairs, self.a.threshold)
        return record

    def _score(self, slots: list[dict], which, checkpoint, root: Path, families: list[str]) -> None:
        """The checkpoint's bad-2 on `root`'s samples, into the slots `which` (root's sample k: the k-th of them)."""
        by_name = {p["name"]: p["bad2"] for p in self.study.probe(checkpoint, root, families)["samples"]}
        for j in which:
            slots[j]["bad2"] = by_name.get(f"{slots[j]['index']:06d}")

    def record(self) -> list[dict]:
        """Every round's weights and probe errors (study.json), and the redraw rule's screening."""
        out = []
        for r in range(self.a.rounds):
            if (self.folder(r) / "weights.json").is_file():
                row = read_json(self.folder(r) / "weights.json")
                if (self.folder(r) / "screen.json").is_file():
                    s = read_json(self.folder(r) / "screen.json")
                    row["screen"] = {k: s[k] for k in ("threshold", "redrawn", "attempts")}
                out.append(row)
        return out


def _probe_summary(probe: dict | None) -> dict | None:
    if probe is None:
        return None
    return {"families": probe["families"], "materials": probe["materials"], "epe": _mean([s["epe"] for s in probe["samples"]])}


def _mean(values) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def _short(weights: dict) -> str:
    fam = weights.get("families", {})
    top = sorted(fam.items(), key=lambda kv: -kv[1])[:3]
    return ", ".join(f"{k} {v:.2f}" for k, v in top) + (f" (+{len(weights) - 1} material roles)" if len(weights) > 1 else "")
