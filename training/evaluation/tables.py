"""Results as tables: one run's (the paper's layout, regions by metrics) and several runs side by side, and
the results file."""

from __future__ import annotations

from pathlib import Path

from clearstereo.training.evaluation.regions import region_order
from clearstereo.training.readers import reader


def compare_table(runs: dict[str, list[dict]], metric: str, patterns: list[str] | None = None) -> tuple[str, dict]:
    """Markdown tables of several evaluation runs side by side ({run name: results}), one per dataset, and the
    numbers as {dataset: {region: {run: value or None}}} (None: the region had no pixels in that run). Regions
    with pixels in no run are left out; `patterns` (fnmatch, e.g. 'first/class*') keeps only those regions.
    An unknown metric or a pattern that matches no region is a ValueError naming what there is."""
    from fnmatch import fnmatch

    known_metrics = sorted({k for res in runs.values() for r in res for m in r["summary"].values() for k in m if k != "images"})
    if metric not in known_metrics:
        raise ValueError(f"--metric {metric}: not in these results (they hold: {', '.join(known_metrics)})")
    all_regions = sorted({reg for res in runs.values() for r in res for reg in r["summary"]}, key=region_order)
    for pat in patterns or []:
        if not any(fnmatch(reg, pat) for reg in all_regions):
            raise ValueError(f"--regions {pat}: matches no region; {nearest_regions(pat, all_regions)}")
    data: dict[str, dict[str, dict[str, float | None]]] = {}
    for run, results in runs.items():
        for r in results:
            for region, m in r["summary"].items():
                if patterns and not any(fnmatch(region, pat) for pat in patterns):
                    continue
                data.setdefault(r["dataset"], {}).setdefault(region, {})[run] = m.get(metric) if m.get("images") else None
    data = {
        ds: {reg: rows[reg] for reg in sorted(rows, key=region_order) if any(v is not None for v in rows[reg].values())}
        for ds, rows in data.items()
    }
    lines = []
    for dataset, rows in data.items():
        lines += [f"### {dataset}: {metric}\n", "| region | " + " | ".join(runs) + " |", "|---|" + "---|" * len(runs)]
        for region, vals in rows.items():
            cells = [("-" if vals.get(run) is None else f"{vals[run]:.3f}") for run in runs]
            lines.append(f"| {region} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines), data


def nearest_regions(pattern: str, regions: list[str]) -> str:
    """What to say of a --regions pattern that matches nothing: the nearest names (a bare 'All' is 'first/All',
    'frist/*' is 'first/*'), never the whole list of some hundred regions."""
    import difflib

    surfaces = sorted({r.split("/", 1)[0] for r in regions})
    same_name = [r for r in regions if r.split("/", 1)[-1].lower() == pattern.lower()]
    candidates = regions + [f"{s}/*" for s in surfaces]
    close = same_name or difflib.get_close_matches(pattern, candidates, 3, 0.5)
    hint = f"did you mean {' or '.join(close)}? " if close else ""
    return f"{hint}(regions are SURFACE/NAME, SURFACE one of {', '.join(surfaces)}, e.g. {regions[0] if regions else 'first/All'})"


def markdown_table(results: list[dict]) -> str:
    """One table per dataset, regions as rows and metrics as columns (the paper's layout)."""
    lines = []
    for r in results:
        cols = reader(r["dataset"]).metrics
        lines.append(f"### {r['dataset']} ({r['resolution']} resolution, {r['iters']} iterations)\n")
        lines.append("| region | images | " + " | ".join(c.upper() if c in ("epe", "rmse") else c for c in cols) + " |")
        lines.append("|---|---|" + "---|" * len(cols))
        empty = []
        for region, m in r["summary"].items():
            if "material:" in region and not m.get("images"):
                empty.append(region)  # a material of the library that this set's images do not show
                continue
            vals = " | ".join(f"{m[c]:.2f}" if c in m else "-" for c in cols)
            lines.append(f"| {region} | {m.get('images', 0)} | {vals} |")
        if empty:
            lines.append(f"\n({len(empty)} material regions with no pixels in these images left out; the JSON has every region)")
        lines.append("")
    return "\n".join(lines)


def write_results(results: list[dict], path: str | Path, data: dict | None = None, hashes: dict | None = None) -> None:
    """evaluate's results file: every set's numbers and where they came from (clearstereo.provenance), `data` the
    {name: folder} of the sets read."""
    from clearstereo.fileio import write_json
    from clearstereo.provenance import provenance

    write_json(path, {"provenance": provenance(data, hashes), "results": results})
