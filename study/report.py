"""A study's report: every number (study.json), each arm's mean and spread across seeds by region beside its
difference to the control (study.md), error bars by region and every run's learning curve (plots/).

The seed rule: an arm's spread is the sample standard deviation (ddof 1) of its per-seed means; a difference
to the control is beyond the spread between seeds when |mean(arm) - mean(control)| exceeds the larger of the two
spreads. With seeds shared by both arms the paired difference (per seed, arm - control) is given too. An arm run
with a single seed has no spread: its differences are reported, never called beyond the noise.
"""

from __future__ import annotations

import json
import math
from fnmatch import fnmatch

import numpy as np

from clearstereo.fileio import atomic_write_text, read_json, write_json
from clearstereo.study.fairness import compared
from clearstereo.training.evaluation.regions import region_order


def spread(values: list[float]) -> float | None:
    return float(np.std(values, ddof=1)) if len(values) >= 2 else None


def compare(arm: dict[int, float], control: dict[int, float]) -> dict:
    """{seed: value} of an arm and the control -> the difference, the seed spread and whether it exceeds it."""
    a, c = list(arm.values()), list(control.values())
    delta = float(np.mean(a) - np.mean(c))
    spreads = [s for s in (spread(a), spread(c)) if s is not None]
    limit = max(spreads) if len(spreads) == 2 else None
    out = {"delta": delta, "spread": limit, "beyond_spread": bool(limit is not None and abs(delta) > limit)}
    shared = sorted(set(arm) & set(control))
    if len(shared) >= 2:
        d = [arm[s] - control[s] for s in shared]
        out["paired"] = {"mean": float(np.mean(d)), "sd": spread(d), "seeds": shared}
    return out


def region_list(present: list[str], patterns: list[str]) -> list[str]:
    """The report's regions: those present that match a pattern, in the patterns' order, then the documented order."""
    out = []
    for pat in patterns:
        out += sorted((r for r in present if fnmatch(r, pat) and r not in out), key=region_order)
    return out


def summarise(study, results: dict) -> dict:
    """{set: {region: {metric: {"arms": {arm: {mean, sd, n, values}}, "vs_control": {arm: compare(...)}}}}} from
    each run's evaluation results ({run name: results})."""
    cfg = study.cfg
    values: dict = {}  # set -> region -> metric -> arm -> {seed: value}
    for run in study.runs:
        for r in results[run.name]:
            for region, m in r["summary"].items():
                if not m.get("images"):
                    continue
                for metric in cfg.metrics:
                    if metric in m and not math.isnan(m[metric]):
                        values.setdefault(r["set"], {}).setdefault(region, {}).setdefault(metric, {}).setdefault(run.arm.name, {})[
                            run.seed
                        ] = m[metric]
    out = {}
    for set_name, regions in values.items():
        for region in region_list(list(regions), cfg.regions):
            for metric, arms in regions[region].items():
                entry = {
                    "arms": {
                        a: {"mean": float(np.mean(list(v.values()))), "sd": spread(list(v.values())), "n": len(v), "values": v}
                        for a, v in arms.items()
                    }
                }
                if cfg.control in arms:
                    entry["vs_control"] = {a: compare(v, arms[cfg.control]) for a, v in arms.items() if a != cfg.control}
                out.setdefault(set_name, {}).setdefault(region, {})[metric] = entry
    return out


def _fmt(mean: float, sd: float | None) -> str:
    return f"{mean:.3f}" if sd is None else f"{mean:.3f} ± {sd:.3f}"


def markdown(study, summary: dict, timings: dict, prov: dict, arms_record: dict, unequal: list[str] = ()) -> str:
    from clearstereo import provenance

    cfg = study.cfg
    arms = [a.name for a in cfg.arms]
    others = [a for a in arms if a != cfg.control]
    b = cfg.budget
    lines = [
        "# Study",
        "",
        *provenance.markdown(prov),
        *(f"- a run evaluated with other code or on another machine: {w}" for w in prov.get("runs_elsewhere", [])),
        "",
        f"Seeds {cfg.seeds}; budget: {b.steps} steps"
        + "".join(f", {k.replace('_', ' ')} {getattr(b, k)}" for k in ("crop", "batch_size", "train_iters", "valid_iters") if getattr(b, k))
        + f"; control arm: **{cfg.control}**. Each cell: mean ± sample sd across seeds (n seeds); Δ: arm − control, "
        "'beyond' where |Δ| exceeds the larger seed spread of the two arms, 'within' where not.",
        "",
        "Distinct pairs (scenes): what an arm's data sets hold; read: the distinct pairs (scenes) a run's steps x batch "
        "draws read, mean over its seeds. Arms another starts from are pre-training, not compared.",
        "",
        "| arm | init | data | steps | draws | distinct pairs (scenes) | read a run | seeds | train time |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    pre = {a.name for a in cfg.arms} - {a.name for a in compared(cfg)}
    for a in cfg.arms:
        t, c = timings.get(a.name, []), arms_record[a.name]
        lines.append(
            f"| {a.name}{' (pre-training)' if a.name in pre else ''} | {a.init or 'random'} | {_data_text(a)} | {c['steps']} | "
            f"{c['draws']} | {c['pairs']} ({c['scenes']}) | {c['read']['pairs']:.1f} ({c['read']['scenes']:.1f}) | "
            f"{', '.join(map(str, a.seeds if a.seeds is not None else cfg.seeds))} | {sum(t) / 60:.1f} min |"
        )
    lines += ["", *(f"- **unequal arms, compared anyway** (--allow-unequal): {u}" for u in unequal)]
    lines.append("")
    for set_name, regions in summary.items():
        for metric in cfg.metrics:
            rows = [(r, m[metric]) for r, m in regions.items() if metric in m]
            if not rows:
                continue
            lines += [f"## {set_name}: {metric}", ""]
            head = ["region", *arms, *(f"Δ {a} (spread)" for a in others)]
            lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            for region, e in rows:
                cells = [region]
                for a in arms:
                    s = e["arms"].get(a)
                    cells.append("-" if s is None else f"{_fmt(s['mean'], s['sd'])} (n={s['n']})")
                for a in others:
                    c = e.get("vs_control", {}).get(a)
                    if c is None:
                        cells.append("-")
                        continue
                    verdict = "no spread" if c["spread"] is None else ("**beyond**" if c["beyond_spread"] else "within")
                    spread_text = "" if c["spread"] is None else f" ({c['spread']:.3f})"
                    cells.append(f"{c['delta']:+.3f}{spread_text} {verdict}")
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
    return "\n".join(lines)


def _data_text(arm) -> str:
    a = arm.adaptive
    rounds = [] if a is None else [f"{a.rounds} rounds x {a.pairs} new pairs, {a.steps} steps each ({a.rule})"]
    return ", ".join([*arm.data, *rounds])


SEED_STYLES = ("-", "--", ":", "-.")  # an arm's seeds told apart in the learning curves


def error_plot(summary_set: dict, metric: str, arms: list[str], title: str):
    """Grouped bars: a group per region, a bar per arm at its mean over seeds, error bars of its seed sd."""
    from clearstereo import figures

    regions = [r for r, m in summary_set.items() if metric in m]
    fig, ax = figures.pyplot().subplots(figsize=(max(6.0, 1.1 * len(regions) * max(1, len(arms)) * 0.5 + 3), 4.2))
    width = 0.8 / max(1, len(arms))
    for k, arm in enumerate(arms):
        xs, ys, es = [], [], []
        for i, r in enumerate(regions):
            s = summary_set[r][metric]["arms"].get(arm)
            if s is not None:
                xs.append(i + k * width)
                ys.append(s["mean"])
                es.append(s["sd"] or 0.0)
        ax.bar(xs, ys, width, yerr=es, capsize=3, label=arm)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(regions))], regions, rotation=25, ha="right", fontsize=8)
    ax.set(title=title, ylabel=f"{metric} (mean ± sd over seeds)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def _train_rows(run) -> list[dict]:
    """A run's train.jsonl rows; an adaptive run's rounds one after another, their steps counted on."""
    a = run.arm.adaptive
    logs = [run.folder / "train.jsonl"] if a is None else [run.folder / f"round{r}" / "train.jsonl" for r in range(a.rounds)]
    rows = []
    for k, log in enumerate(logs):
        if log.is_file():
            offset = 0 if a is None else k * a.steps
            rows += [{**r, "step": r["step"] + offset} for r in map(json.loads, filter(str.strip, log.read_text().splitlines()))]
    return rows


def learning_curves(study):
    """Training loss and EPE of every run against its step, a colour per arm, a run from an arm's checkpoint
    drawn on from its parent's last step (a running mean over 1/8 of the run's steps)."""
    from clearstereo import figures

    plt = figures.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    colours = {a.name: f"C{i}" for i, a in enumerate(study.cfg.arms)}
    for run in study.runs:
        rows = _train_rows(run)
        if not rows:
            continue
        offset, p = 0, run.parent
        while p is not None:
            offset, p = offset + p.steps, p.parent
        steps = np.array([r["step"] for r in rows]) + offset
        for ax, key in zip(axes, ("loss", "epe")):
            v = np.array([r[key] for r in rows], dtype=float)
            w = max(1, len(v) // 8)  # batches of a few crops swing by 10x: a wide window shows the trend
            smooth = np.convolve(v, np.ones(w) / w, mode="valid")
            seeds = sorted(s.seed for s in study.runs if s.arm is run.arm)
            style = SEED_STYLES[seeds.index(run.seed) % len(SEED_STYLES)]
            ax.plot(
                steps[w - 1 :],
                smooth,
                color=colours[run.arm.name],
                alpha=0.8,
                lw=1.2,
                linestyle=style,
                label=f"{run.arm.name} seed {run.seed}",
            )
    for ax, key in zip(axes, ("training loss", "training EPE (px)")):
        ax.set(xlabel="step (a fine-tuning arm continues its init arm's steps)", ylabel=key, yscale="log")
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle("learning curves: a colour per arm, a line style per seed")
    fig.tight_layout()
    return fig


def rounds_record(study) -> dict:
    """{arm: {seed: [each round's weights.json]}} of the adaptive arms."""
    from clearstereo.study.engine import Rounds

    out: dict = {}
    for run in study.runs:
        if run.arm.adaptive is not None:
            out.setdefault(run.arm.name, {})[str(run.seed)] = Rounds(study, run).record()
    return out


def rounds_markdown(rounds: dict) -> str:
    """A table per adaptive arm: each round's probe EPE and its three heaviest family weights."""
    lines = []
    for arm, seeds in rounds.items():
        lines += [
            f"## {arm}: rounds",
            "",
            "Each round's probe EPE (the checkpoint it starts from, on pairs rendered for the purpose), the family "
            "weights it set (the three heaviest; every factor's in study.json) and, under the redraw rule, how many "
            "of its pairs were above the bad-2 threshold and drawn anew.",
            "",
            "| seed | round | rule | probe EPE | families (heaviest three) | redrawn |",
            "|---|---|---|---|---|---|",
        ]
        for seed, rows in seeds.items():
            for row in rows:
                fam = sorted(_normalised(row["weights"].get("families", {})).items(), key=lambda kv: -kv[1])[:3]
                pe = row["probe_errors"]
                epe = "-" if pe is None or pe["epe"] is None else f"{pe['epe']:.3f}"
                sc = row.get("screen")
                redrawn = "-" if sc is None else f"{sc['redrawn']} (bad-2 > {sc['threshold']:g} %)"
                lines.append(
                    f"| {seed} | {row['round']} | {row['rule']} | {epe} | {', '.join(f'{k} {v:.2f}' for k, v in fam)} | {redrawn} |"
                )
        lines.append("")
    return "\n".join(lines)


def _normalised(w: dict[str, float]) -> dict[str, float]:
    """Weights as shares (the uniform rule keeps the generator's, which need not sum to one)."""
    total = sum(w.values())
    return {k: v / total for k, v in w.items()} if total > 0 else w


def weights_plot(arm: str, seeds: dict):
    """Each family's weight against the round, a line style per seed; beside it the probe EPE of each family."""
    from clearstereo import figures

    fig, axes = figures.pyplot().subplots(1, 2, figsize=(11, 4))
    families = sorted({k for rows in seeds.values() for row in rows for k in row["weights"].get("families", {})})
    colours = {f: f"C{i % 10}" for i, f in enumerate(families)}
    for j, rows in enumerate(seeds.values()):
        style = SEED_STYLES[j % len(SEED_STYLES)]
        rounds = [row["round"] for row in rows]
        for f in families:
            w = [_normalised(row["weights"].get("families", {})).get(f, np.nan) for row in rows]
            axes[0].plot(rounds, w, style, marker="o", color=colours[f], label=f if j == 0 else None)
            e = [np.nan if row["probe_errors"] is None else row["probe_errors"]["families"].get(f, np.nan) for row in rows]
            axes[1].plot(rounds, e, style, marker="o", color=colours[f])
    axes[0].set(xlabel="round", ylabel="family weight (sums to one)", title=f"{arm}: the weights each round set")
    axes[1].set(xlabel="round", ylabel="probe EPE (px)", title="the probe's error by family")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def _where(prov: dict | None) -> dict | None:
    """The code and machine of a record (an evaluation made before records had one: None)."""
    if prov is None:
        return None
    return {
        "commit": prov["code"]["commit"],
        "dirty": prov["code"]["dirty"],
        "cpu": prov["machine"]["cpu"],
        "gpu": prov["machine"].get("gpu"),
    }


def identity(study) -> dict:
    """What the study's numbers depend on besides the code: each rendered data set's config hash (the dataset's
    identity, dataset.config.config_hash: a changed default of the room preset changes it) and a hash of each
    run's training config. `bench/tables.py --check` computes it again from the study file with today's code: a kept
    table whose study would now render other data or train otherwise is stale."""
    import hashlib

    from clearstereo.dataset.config import config_hash
    from clearstereo.schema import to_dict

    def short(obj) -> str:
        return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]

    data = {name: config_hash(to_dict(study.render_config(name))) for name, e in study.cfg.data.items() if e.render is not None}

    def run_id(run) -> str:  # an adaptive run: its generator and rule too (plain runs' hashes as they were)
        train = to_dict(study.train_config(run))
        return short(train if run.arm.adaptive is None else {"train": train, "adaptive": to_dict(run.arm.adaptive)})

    return {"data": data, "train": {run.name: run_id(run) for run in study.runs}}


def data_used(study) -> dict:
    """{name: folder} of every data set the study trains or evaluates on, in the order the study file names them."""
    from clearstereo.training.config import split_spec

    out = {}
    for spec in [*(s for a in study.cfg.arms for s in a.data), *study.cfg.evaluate]:
        name = split_spec(spec)[1]
        out.setdefault(name, study.data_root(name))
    return out


def write_report(study) -> dict:
    from clearstereo import figures, provenance
    from clearstereo.study import fairness

    cfg, out = study.cfg, study.out
    evals = {run.name: read_json(study.eval_file(run)) for run in study.runs}
    results = {name: e["results"] for name, e in evals.items()}  # every number, per image too
    summary = summarise(study, results)
    timings: dict[str, list[float]] = {}
    runs = []
    for run in study.runs:
        done = read_json(run.done_file)
        timings.setdefault(run.arm.name, []).append(done["seconds"])
        runs.append(
            {
                "arm": run.arm.name,
                "seed": run.seed,
                "folder": str(run.folder),
                "checkpoint": str(run.checkpoint()),
                "init": str(run.parent.checkpoint()) if run.parent else run.arm.init,
                "steps": run.steps,
                "train_seconds": done["seconds"],
                "evaluated_with": _where(evals[run.name].get("provenance")),
                "results": results[run.name],
            }
        )
    prov = provenance.provenance(data_used(study), study.hashes)
    prov["runs_elsewhere"] = sorted({str(r["evaluated_with"]) for r in runs if r["evaluated_with"] not in (None, _where(prov))})
    arms_record = {}
    for arm in cfg.arms:
        read = [fairness.drawn(study, r) for r in study.runs if r.arm is arm]
        arms_record[arm.name] = {**study.counts[arm.name], "read": fairness.mean_drawn(read), "read_per_seed": read}
    record = {"control": cfg.control, "seeds": cfg.seeds, "provenance": prov, "identity": identity(study), "out": str(out)}
    record |= {"arms": arms_record, "unequal": study.unequal, "rounds": rounds_record(study)}
    write_json(out / "study.json", {**record, "summary": summary, "runs": runs})
    atomic_write_text(
        out / "study.md", markdown(study, summary, timings, prov, arms_record, study.unequal) + rounds_markdown(record["rounds"])
    )
    plots = out / "plots"
    plots.mkdir(exist_ok=True)
    written = [out / "study.json", out / "study.md"]
    arms = [a.name for a in cfg.arms]
    for k, (set_name, regions) in enumerate(summary.items()):
        for metric in cfg.metrics:
            if any(metric in m for m in regions.values()):
                name = f"errors_{k}_{set_name.partition('=')[2].replace('/', '_')[-40:]}_{metric}.png"
                written.append(figures.save(error_plot(regions, metric, arms, f"{set_name}: {metric}"), plots / name))
    written.append(figures.save(learning_curves(study), plots / "learning_curves.png"))
    for arm, seeds in record["rounds"].items():
        written.append(figures.save(weights_plot(arm, seeds), plots / f"rounds_{arm}.png"))
    return {"files": [str(p) for p in written]}
