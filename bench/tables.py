"""The measured tables of the README and docs/, made from the result files kept in the repository (bench/results/).

  python bench/tables.py            rewrite every generated table in README.md and docs/*.md from its file
  python bench/tables.py --check    exit 1 naming each table that differs from what its file gives, each kept
                                    study whose data or training today's defaults would change, and each table
                                    that is in no block below
  python bench/tables.py keep STUDY_DIR DEST --study configs/study_x.yaml [--without SET:NAME,...]
                                    a study's study.json as a kept file: every number but the per-image ones
                                    (--without: a held-out set summarised again without the named samples)

Every table in the markdown sits in one of three blocks:
  <!-- table KIND FILE [KEY=VALUE ...] -->  ...  <!-- /table -->
      generated: the table and a line naming its file, commit, libraries, machine and data (the file's provenance)
  <!-- typed as-of=COMMIT -->  ...  <!-- /typed -->
      typed from a run at COMMIT whose result file was not kept; not regenerated (re-measure it to make it a table)
  <!-- reference -->  ...  <!-- /reference -->
      not a measurement (the layout)
A generated table from a file that predates provenance records takes as-of=COMMIT. A kept study whose identity
(study.report.identity: its data's config hashes, its runs' training configs) differs from what the study file
gives with today's code is stale: re-measure it, or add stale-ok to its block to keep it, marked as of its commit.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BLOCK = re.compile(r"<!-- (?P<kind>table|typed|reference)(?P<args>[^>]*?) -->\n(?P<body>.*?)<!-- /(?P=kind) -->\n", re.S)
FENCE = re.compile(r"^```.*?^```\n", re.S | re.M)
METRIC_NAMES = {"epe": "EPE", "rmse": "RMSE"}


def metric_name(key: str) -> str:
    return METRIC_NAMES.get(key) or (f"{key[:3]}-{key[3:]} %" if key.startswith("bad") else key)


def load(root: Path, name: str) -> dict:
    path = root / name
    if not path.is_file():
        raise ValueError(f"{name}: no such kept result file")
    return json.loads(path.read_text())


# --- what a table says about where it came from ----------------------------------------------------------------
def source_line(files: list[str], records: list[dict], args: dict) -> str:
    """Each file's commit, libraries, machine and data; a file that predates the record names its commit in the
    block (as-of=COMMIT for the first file, before-as-of=COMMIT for the check table's second)."""
    parts = []
    for k, (name, rec) in enumerate(zip(files, records)):
        prov = rec.get("provenance")
        if not prov or not prov.get("code", {}).get("commit"):
            key = "as-of" if k == 0 else "before-as-of"
            commit = args.get(key)
            if commit is None:
                raise ValueError(f"{name}: records no commit (made before result files kept one): give {key}=COMMIT")
            parts.append(f"`{name}`, measured at commit {commit} before result files recorded their provenance")
            continue
        code, libs, m = prov["code"], prov["libraries"], prov["machine"]
        lib_text = ", ".join(f"{k} {libs[k]}" for k in ("torch", "mitsuba", "bpy", "numpy") if libs.get(k))
        machine = f"{m['cpu']} ({m['usable_cpus']} CPUs{', ' + str(m['torch_threads']) + ' torch threads' if 'torch_threads' in m else ''})"
        machine += f", GPU {m['gpu']}" if m.get("gpu") else ", no GPU"
        data = "; data " + ", ".join(f"{k} {v['sha256'][:12]}" for k, v in prov.get("data", {}).items()) if prov.get("data") else ""
        dirty = " (a dirty tree)" if code.get("dirty") else ""
        parts.append(f"`{name}`: commit {code['commit'][:10]}{dirty}, clearstereo {code['clearstereo']}, {lib_text}; {machine}{data}")
    return "*From " + "; ".join(parts) + ".*\n"


# --- the kinds of table ---------------------------------------------------------------------------------------
def _mean_sd(entry: dict | None) -> str:
    if entry is None:
        return ""
    return f"{entry['mean']:.2f}" if entry["sd"] is None else f"{entry['mean']:.2f} ± {entry['sd']:.2f}"


def _delta(c: dict) -> str:
    if c["spread"] is None:
        return f"{c['delta']:+.2f} (no spread)"
    text = f"{c['delta']:+.2f} ({c['spread']:.2f}) {'**beyond**' if c['beyond_spread'] else 'within'}"
    if "paired" in c and c["paired"]["sd"] is not None:
        text += f"; paired {c['paired']['mean']:+.2f} ± {c['paired']['sd']:.2f}"
    return text


def study_table(rec: dict, args: dict) -> str:
    """Rows set x region x metric; a column per arm (mean ± sd over seeds, a single seed's value alone); Δ of one arm.
    label:ARM=TEXT and set:SET=TEXT name a column and a set as the table shows them; regions:SET=R1,R2 gives a set
    regions of its own (a real pair has only All)."""
    arms = args["arms"].split(",")
    labels = {a: args.get(f"label:{a}", a) for a in arms}
    delta = args.get("delta")
    head = ["held-out set", "region", "metric", *(labels[a] for a in arms)]
    if delta:
        head.append(f"Δ {labels[delta]} − {labels[rec['control']]} (seed spread)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for set_name in args["sets"].split(","):
        key = next((k for k in rec["summary"] if k.partition("=")[2] == set_name), set_name)  # KIND=NAME, any kind
        regions = rec["summary"][key]
        for region in args.get(f"regions:{set_name}", args["regions"]).split(","):
            for metric in args["metrics"].split(","):
                e = regions[region][metric]
                cells = [args.get(f"set:{set_name}", set_name), region, metric_name(metric), *(_mean_sd(e["arms"].get(a)) for a in arms)]
                if delta:
                    cells.append(_delta(e["vs_control"][delta]))
                lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def scale_table(rec: dict, args: dict) -> str:
    head = "| samples | grow by one (s) | again (s) | check, 2 workers (s) | check ms a sample | stats (s) | check --repair of one damaged sample (s) | reader start-up: manifest index / every folder (s) |"
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for r in rec["rows"]:
        shard = "check_shard_of_100_s" in r
        check = f"{r['check_shard_of_100_s']:.1f} (one shard of 100)" if shard else f"{r['check_s']:.1f} (all)"
        stats = f"{r['stats_s']:.1f}" if "stats_s" in r else "-"
        repair = f"{r['repair_one_s']:.1f} ({'its shard' if shard else 'all'})"
        lines.append(
            f"| {r['samples']:,} | {r['grow_by_one_s']:.1f} | {r['grow_by_one_again_s']:.1f} | {check} | {r['check_ms_per_sample']:.0f} | "
            f"{stats} | {repair} | {r['reader_startup_s']:.2f} / {r['reader_folder_scan_s']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def bytes_table(rec: dict, args: dict) -> str:
    lines = [
        "| size | pairs | standard | compact | standard, `--labels none` | compact, `--labels none` |",
        "|---|---|---|---|---|---|",
    ]
    for size, e in rec.items():
        if size == "provenance":
            continue
        s, c = e["standard"], e["compact"]
        lines.append(
            f"| {size} | {e['pairs']} | {s['MB_per_pair']:.2f} | **{c['MB_per_pair']:.2f}** | "
            f"{s['MB_per_pair_labels_none']:.2f} | {c['MB_per_pair_labels_none']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def check_table(rec: dict, before: dict, args: dict) -> str:
    timed = "check_ms_per_sample" in rec["all"]  # files since the bench timed the checks
    ms = ["ms a sample"] if timed else []
    cols = ["size, spp", "samples", "false alarms", "judged", "moved 1 px caught, +1 / -1 (of judged)", *ms]
    cols += ["rule before: false alarms", "judged", "moved caught, +1 / -1", *ms]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]

    def cells(v: dict, bold: bool = False) -> str:
        fa = f"**{v['false_alarms']}**" if bold else str(v["false_alarms"])
        ms = f" | {v['check_ms_per_sample']:.0f}" if timed else ""
        return f"{fa} | {v['judged']} | {v['caught_moved_+1px']} / {v['caught_moved_-1px']}{ms}"

    def order(key: str) -> tuple:
        size, spp = key.split()
        w, h = size.split("x")
        return int(w), int(h), int(spp[3:])

    for key in sorted(rec["by_size"], key=order):
        v, b = rec["by_size"][key], before["by_size"][key]
        size, spp = key.split()
        lines.append(f"| {size}, {spp[3:]} | {v['samples']} | {cells(v)} | {cells(b)} |")
    lines.append(f"| all | {rec['all']['samples']} | {cells(rec['all'], bold=True)} | {cells(before['all'])} |")
    return "\n".join(lines) + "\n"


def reproducibility_table(rec: dict, args: dict) -> str:
    lines = [
        "| the tiny study run | numbers identical | values that differ | largest difference, any region: EPE / bad-x | on first/All: EPE / bad-x | training loss, first / last step (relative) | data sets byte-identical |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rec["comparisons"]:
        m, w, loss = row["max_abs_difference"], row["max_abs_difference_first_all"], row["training_loss_relative_difference"]
        same_data = sum(row["data_identical"].values())
        lines.append(
            f"| {row['name']} | {'yes' if row['identical'] else 'no'} | {row['values_differing']} of {row['values']} | "
            f"{m['epe']:.4f} px / {m['bad']:.2f} points | {w['epe']:.4f} px / {w['bad']:.2f} points | "
            f"{loss['first_step']:.1e} / {loss['last_step']:.1e} | {same_data} of {len(row['data_identical'])} |"
        )
    room = rec.get("room_data_one_core")
    if room is not None:
        lines.append(
            f"| 2 room pairs (sensor noise, OIDN) rendered on one core against two | | | | | | {'1 of 1' if room['identical'] else '0 of 1'} |"
        )
    return "\n".join(lines) + "\n"


STAGE_NAMES = {
    "scene_build_s": "scene translation (textures, meshes)",
    "light_probe_s": "light probe (`mitsuba_lights`)",
    "trace_s": "tracing both views",
    "guides_s": "denoiser's guides",
    "denoise_s": "denoising (OIDN)",
    "ground_truth_s": "ground truth (beside the renderer unless it runs before)",
    "ground_truth_wait_s": "ground truth waited for",
    "write_s": "writing images, meta",
}


def _labels(args: dict, names: list[str]) -> list[str]:
    return [args.get(f"label:{n}", n) for n in names]


def _sd(values: list[float]) -> float:
    """The study's seed spread (sample sd), 0 for a single value."""
    from clearstereo.study.report import spread

    return spread(values) or 0.0


def stages_table(rec: dict, args: dict) -> str:
    """render_bench: where a pair's time goes, seconds (mean over the scenes), a column per configuration
    (configs=A,B,...); the pairs an hour, and with base=NAME each one's ratio to it, scene by scene."""
    row = next(r for r in rec["results"] if r["size"] == args.get("size", r["size"]))
    names = args["configs"].split(",")
    runs = [row["render"][n] for n in names]
    lines = ["| stage | " + " | ".join(_labels(args, names)) + " |", "|---|" + "---|" * len(names)]
    for key, label in STAGE_NAMES.items():
        lines.append(f"| {label} | " + " | ".join(f"{r['stages_s'][key]:.2f}" for r in runs) + " |")
    lines.append(
        "| **a pair, all told** | "
        + " | ".join(f"**{r['pair_s']:.1f}** ({min(r['pair_s_each']):.1f}-{max(r['pair_s_each']):.1f})" for r in runs)
        + " |"
    )
    lines.append("| pairs an hour | " + " | ".join(f"{r['pairs_per_hour']:.0f}" for r in runs) + " |")
    base = args.get("base")
    if base:
        b = row["render"][base]["pair_s_each"]
        cells = []
        for r in runs:
            ratios = [x / y for x, y in zip(b, r["pair_s_each"])]
            mean = sum(ratios) / len(ratios)
            cells.append(
                f"**{row['render'][base]['pair_s'] / r['pair_s']:.2f}x** (scene by scene {min(ratios):.2f}-{max(ratios):.2f}, {mean:.2f} ± {_sd(ratios):.2f})"
            )
        lines.append(f"| pairs an hour against {args.get(f'label:{base}', base)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def quality_table(rec: dict, args: dict) -> str:
    """quality_bench: a row per configuration (configs=A,B,...): PSNR (ssim: and SSIM) on each region of
    columns=glass,metal,matte, the left-right warp error, the fine detail kept (where the file has it: the fine
    luma power over the reference's, mean and range over the scenes) and the seconds a pair; with base=NAME each
    value's difference to it, the mean ± sd of the per-scene differences."""
    names = args["configs"].split(",")
    regions = args.get("columns", "glass,metal,matte").split(",")
    base = rec["results"][args["base"]] if args.get("base") else None
    unit = args.get("unit", "scenes")
    head = ["configuration"]
    for region in regions:
        n = rec["results"][names[0]][region]["images"]
        head.append(f"{region}{' PSNR / SSIM' if 'ssim' in args else ''}" + (f" ({n} {unit})" if n < rec["scenes"] else ""))
    detail = "fine_power_ratio" in rec["results"][names[0]]  # files since the bench measured the detail kept
    head += ["L-R warp error", *(["fine detail (of the reference's)"] if detail else []), "s a pair"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def diff(now: list[float], then: list[float], scale: float = 1.0, suffix: str = "") -> str:
        d = [(x - y) * scale for x, y in zip(now, then)]
        return f" ({sum(d) / len(d):+.2f} ± {_sd(d):.2f}{suffix})"

    for name, label in zip(names, _labels(args, names)):
        r = rec["results"][name]
        cells = [label]
        for region in regions:
            text = f"{r[region]['psnr']:.2f} dB" + (f" / {r[region]['ssim']:.2f}" if "ssim" in args else "")
            if base is not None and r is not base:
                text += diff(r[region]["psnr_per_scene"], base[region]["psnr_per_scene"])
            cells.append(text)
        text = f"{r['lr_warp_error']:.5f}"
        if base is not None and r is not base:
            text += diff(r["lr_warp_error_per_scene"], base["lr_warp_error_per_scene"], 1e3, " ×10⁻³")
        cells.append(text)
        if detail:
            ratios = r["fine_power_ratio_per_scene"]
            cells.append(f"{r['fine_power_ratio']:.2f} ({min(ratios):.2f}-{max(ratios):.2f})")
        cells.append(f"{r['seconds_per_pair']:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


AGREEMENT_REGIONS = {"whole": "whole image", "class0": "0 matte", "class1": "1 glossy", "class2": "2 metal", "class3": "3 glass"}


def agreement_table(rec: dict, args: dict) -> str:
    """backend_agreement: per region, the relative difference of Cycles' mean colour from Mitsuba's (median and
    largest over the scenes) beside Mitsuba's own noise (another seed), plain and without the brightest 0.5 % of
    each region's pixels (the fireflies)."""
    lines = [
        "| region | scenes | Cycles against Mitsuba: median | largest | trimmed: median | largest | Mitsuba against itself (noise): median / largest | trimmed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, label in AGREEMENT_REGIONS.items():
        if key in rec["summary"]:
            s, n = rec["summary"][key], sum(key in r for r in rec["scenes"])
            lines.append(
                f"| {label} | {n} | {100 * s['median_difference']:.1f} % | {100 * s['max_difference']:.1f} % | "
                f"{100 * s['median_difference_trimmed']:.1f} % | {100 * s['max_difference_trimmed']:.1f} % | "
                f"{100 * s['median_noise']:.1f} / {100 * s['max_noise']:.1f} % | {100 * s['median_noise_trimmed']:.1f} / {100 * s['max_noise_trimmed']:.1f} % |"
            )
    return "\n".join(lines) + "\n"


KINDS = {"reproducibility": reproducibility_table, "stages": stages_table, "quality": quality_table, "agreement": agreement_table}


def render_block(args_text: str, root: Path) -> str:
    """The text of one generated block: its table and the line saying where it came from."""
    words = shlex.split(args_text)
    if len(words) < 2:
        raise ValueError(f"<!-- table{args_text} -->: expected KIND FILE [KEY=VALUE ...]")
    kind, name, rest = words[0], words[1], words[2:]
    args = dict(w.split("=", 1) if "=" in w else (w, "") for w in rest)
    rec = load(root, name)
    files, records = [name], [rec]
    if kind == "study":
        body = study_table(rec, args)
    elif kind == "scale":
        body = scale_table(rec, args)
    elif kind == "bytes":
        body = bytes_table(rec, args)
    elif kind == "check":
        before = load(root, args["before"])
        body = check_table(rec, before, args)
        files, records = [name, args["before"]], [rec, before]
    elif kind in KINDS:
        body = KINDS[kind](rec, args)
    else:
        raise ValueError(f"<!-- table {kind} ...: no such kind (study, scale, bytes, check, {', '.join(KINDS)})")
    note = source_line(files, records, args)
    if kind == "study" and "stale-ok" in args:
        note += f"*Marked as of commit {(rec['provenance']['code']['commit'] or '')[:10]}: today's defaults would change {', '.join(stale(rec, args, root)) or 'nothing'}.*\n"
    return body + "\n" + note


def stale(rec: dict, args: dict, root: Path) -> list[str]:
    """The data sets and runs of a kept study that the study file, read by today's code, would make otherwise."""
    from clearstereo.study.config import load_study
    from clearstereo.study.report import identity
    from clearstereo.study.run import Study

    if "study" not in args:
        raise ValueError("a study table takes study=FILE (the study file its kept result came from)")
    cfg, base = load_study(root / args["study"])
    now = identity(Study(cfg, base, rec["out"], progress=False))
    then = rec["identity"]
    out = [f"data {k}" for k in sorted(set(now["data"]) | set(then["data"])) if now["data"].get(k) != then["data"].get(k)]
    return out + [f"run {k}" for k in sorted(set(now["train"]) | set(then["train"])) if now["train"].get(k) != then["train"].get(k)]


# --- reading and writing the markdown ------------------------------------------------------------------------
def loose_tables(text: str) -> list[int]:
    """Line numbers of tables in no block (code fences left out)."""
    masked = BLOCK.sub(lambda m: "\n" * m.group(0).count("\n"), FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text))
    lines = masked.split("\n")
    return [i + 1 for i, line in enumerate(lines) if line.startswith("|") and (i == 0 or not lines[i - 1].startswith("|"))]


def problems(path: Path, root: Path = ROOT) -> list[str]:
    text = path.read_text()
    out = [f"{path.name}:{n}: a table in no block (table, typed or reference)" for n in loose_tables(text)]
    for m in BLOCK.finditer(text):
        line = text[: m.start()].count("\n") + 1
        where = f"{path.name}:{line}"
        if m["kind"] == "typed":
            if not re.fullmatch(r" as-of=[0-9a-f]{7,40}", m["args"]):
                out.append(f"{where}: a typed table takes as-of=COMMIT, the commit it was measured at")
            elif m["body"] != typed_body(m):
                out.append(f"{where}: a typed table ends with the line saying so: {typed_note(m['args'].strip()[6:]).strip()}")
            continue
        if m["kind"] != "table":
            continue
        try:
            want = render_block(m["args"], root)
            words = shlex.split(m["args"])
            if words[0] == "study" and "stale-ok" not in words:
                changed = stale(load(root, words[1]), dict(w.split("=", 1) if "=" in w else (w, "") for w in words[2:]), root)
                if changed:
                    out.append(
                        f"{where}: {words[1]} is stale: today's defaults would change {', '.join(changed)} (re-measure, or add stale-ok)"
                    )
        except (ValueError, KeyError) as e:
            out.append(f"{where}: {e}")
            continue
        if m["body"] != want:
            got, exp = m["body"].splitlines(), want.splitlines()
            k = next((i for i, (a, b) in enumerate(zip(got, exp)) if a != b), min(len(got), len(exp)))
            shown = got[k] if k < len(got) else "(end of table)"
            out.append(
                f"{where}: differs from {shlex.split(m['args'])[1]} at its line {k + 1}: {shown!r}, the file gives {exp[k] if k < len(exp) else '(end)'!r}"
            )
    return out


def typed_note(commit: str) -> str:
    return f"*Typed from a run at commit {commit}; its result file was not kept, so this table is not regenerated.*\n"


def typed_body(m: re.Match) -> str:
    """A typed block's table, then the line that says it is typed (written again where missing)."""
    table = "".join(line + "\n" for line in m["body"].splitlines() if line.startswith("|"))
    return table + "\n" + typed_note(m["args"].strip().removeprefix("as-of="))


def _block(m: re.Match, root: Path) -> str:
    if m["kind"] == "table":
        return f"<!-- table{m['args']} -->\n{render_block(m['args'], root)}<!-- /table -->\n"
    if m["kind"] == "typed":
        return f"<!-- typed{m['args']} -->\n{typed_body(m)}<!-- /typed -->\n"
    return m.group(0)


def rewrite(path: Path, root: Path = ROOT) -> bool:
    text = path.read_text()
    new = BLOCK.sub(lambda m: _block(m, root), text)
    if new != text:
        path.write_text(new)
    return new != text


def keep(study_dir: Path, dest: Path, study_file: Path, without: list[str] = ()) -> None:
    """study.json as a kept file: its record, its identity and its summary (every arm's per-seed value in each region
    the study reports); the runs without their per-region and per-image numbers (the study's evals/ hold them).
    `without`: "SET:NAME[,NAME...]", a held-out set again without the named samples (an outlier found on reading
    the per-image numbers), summarised as the study summarises (per-image means), as the set "SET without NAME"."""
    from clearstereo.study.config import load_study
    from clearstereo.study.report import identity, summarise
    from clearstereo.study.run import Study
    from clearstereo.training.metrics import average

    path = study_dir / "study.json"
    if not path.is_file():
        raise SystemExit(f"keep: {path} not found: expected the folder a study wrote (its study.json)")
    rec = json.loads(path.read_text())
    cfg, base = load_study(study_file)
    study = Study(cfg, base, study_dir, progress=False)
    for spec in without:
        set_name, _, names = spec.partition(":")
        set_key, drop = (set_name if "=" in set_name else f"clearstereo={set_name}"), set(names.split(","))
        results = {}
        for run in rec["runs"]:
            found = [r for r in run["results"] if r["set"] == set_key]
            if not found or not drop <= {row["name"] for row in found[0]["per_image"]}:
                raise SystemExit(
                    f"keep --without {spec}: run {run['arm']}/seed{run['seed']} has no set {set_key} holding {', '.join(sorted(drop))}"
                )
            rows = [row for row in found[0]["per_image"] if row["name"] not in drop]
            regions = sorted({k for row in rows for k in row if k != "name"})
            summary = {region: average([row.get(region) for row in rows]) for region in regions}
            results[f"{run['arm']}/seed{run['seed']}"] = [{"set": f"{set_key} without {','.join(sorted(drop))}", "summary": summary}]
        for set_key_new, regions in summarise(study, results).items():
            rec["summary"][set_key_new] = regions
    for run in rec["runs"]:
        for r in run["results"]:
            r.pop("per_image", None)
            r.pop("summary", None)
    if "identity" not in rec:  # a study.json from before the report recorded it: today's code, from its study file
        rec["identity"] = identity(study)
        rec["out"] = str(study_dir)
        rec["identity_computed_later"] = True
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(rec, indent=1) + "\n")


def docs(root: Path = ROOT) -> list[Path]:
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 naming every stale or loose table")
    sub = ap.add_subparsers(dest="command")
    k = sub.add_parser("keep", help="a study's study.json as a kept result file")
    k.add_argument("study_dir", type=Path)
    k.add_argument("dest", type=Path)
    k.add_argument("--study", type=Path, required=True, help="the study file it was run from")
    k.add_argument("--without", action="append", default=[], metavar="SET:NAME[,NAME]", help="also summarise SET without these samples")
    args = ap.parse_args()
    if args.command == "keep":
        keep(args.study_dir, args.dest, args.study, args.without)
        return 0
    if args.check:
        found = [p for path in docs() for p in problems(path)]
        print("\n".join(found) if found else "every table is what its kept file gives")
        return 1 if found else 0
    for path in docs():
        if rewrite(path):
            print(f"rewrote {path.relative_to(ROOT)}")
    found = [p for path in docs() for p in problems(path)]
    print("\n".join(found) if found else "every table is what its kept file gives")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
