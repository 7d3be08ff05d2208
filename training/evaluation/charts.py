"""Several evaluation runs as charts: grouped bars per region, a panel per region group."""

from __future__ import annotations

from pathlib import Path

from clearstereo.training.evaluation.regions import region_group


def compare_charts(data: dict, metric: str, out: Path, runs: list[str]) -> list[Path]:
    """One figure per dataset (compare_DATASET_METRIC.png), see `compare_plot`."""
    from clearstereo import figures

    return [figures.save(compare_plot(rows, metric, runs, ds), Path(out) / f"compare_{ds}_{metric}.png") for ds, rows in data.items()]


PANEL_REGIONS = 12


def compare_plot(rows: dict, metric: str, runs: list[str], dataset: str):
    """A panel of grouped bars for each region group (first-surface regions, behind regions, then their
    materials), one bar per run, a gap where a run has no pixels in that region."""
    from clearstereo import figures

    groups: dict[str, list[str]] = {}
    for region in rows:
        groups.setdefault(region_group(region), []).append(region)
    panels = {}  # at most PANEL_REGIONS a panel: long material lists go on over several
    for group, regions in groups.items():
        for k in range(0, len(regions), PANEL_REGIONS):
            panels[group + (f" ({k // PANEL_REGIONS + 1})" if len(regions) > PANEL_REGIONS else "")] = regions[k : k + PANEL_REGIONS]
    groups = panels
    widest = max(len(g) for g in groups.values())
    fig, axes = figures.pyplot().subplots(
        len(groups), 1, figsize=(min(18.0, max(6.0, 0.3 * widest * max(2, len(runs)) + 2.5)), 3.4 * len(groups)), squeeze=False
    )
    width = 0.8 / max(1, len(runs))
    for ax, (group, regions) in zip(axes[:, 0], groups.items()):
        for k, run in enumerate(runs):
            vals = [rows[r].get(run) for r in regions]
            xs = [i + k * width for i, v in enumerate(vals) if v is not None]
            ax.bar(xs, [v for v in vals if v is not None], width, label=run, color=f"C{k}")
        labels = [r.rpartition("/")[2].removeprefix("material:") for r in regions]
        ax.set_xticks([i + 0.4 - width / 2 for i in range(len(regions))], labels, rotation=30, ha="right", fontsize=8)
        ax.set_xlim(-0.5, max(widest, 4) - 0.5 + 0.8 - width)  # every panel's bars as wide as the fullest panel's
        ax.set(title=f"{dataset}: {metric}, {group}", ylabel=metric)
    # one legend for the figure, above the panels: never over a bar
    handles, names = axes[0, 0].get_legend_handles_labels()
    height = fig.get_figheight()
    fig.legend(handles, names, loc="upper center", ncol=max(1, len(runs)), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / height))
    return fig
