"""Evaluation with the paper's protocol: all regions, no disparity cap, per-image averages, padding to x32.

Regions and metrics per dataset:
  booster      quarter resolution, valid = GT > 1 after scaling; All / Trans / NonTrans / class 0-3;
               EPE, RMSE, bad-2/3/5/6/8
  middlebury   All (finite GT) / NonOcc (mask0nocc == 255) / Occ; EPE, bad-2
  eth3d        All (finite GT); EPE, bad-1
  kitti        All (GT > 0); EPE, bad-3
  sceneflow    All (finite, |d| < 512); EPE, bad-1, bad-3
  clearstereo  first-surface and behind labels, each All / Trans / NonTrans / class 0-3; EPE, RMSE, bad-1/2/3
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from clearstereo.model.inference import predict_disparity
from clearstereo.training.metrics import average, image_metrics
from clearstereo.training.mix import DataSpec
from clearstereo.training.readers import LayoutError, open_dataset

METRICS = {
    "booster": ("epe", "rmse", "bad2", "bad3", "bad5", "bad6", "bad8"),
    "middlebury": ("epe", "bad2"),
    "eth3d": ("epe", "bad1"),
    "kitti": ("epe", "bad3"),
    "sceneflow": ("epe", "bad1", "bad3"),
    "clearstereo": ("epe", "rmse", "bad1", "bad2", "bad3"),
    "transcene": ("epe", "rmse", "bad1", "bad2", "bad3"),
}
DEFAULT_RESOLUTION = {"booster": "quarter"}
SCALES = {"full": 1.0, "half": 0.5, "quarter": 0.25}


def _resize_sample(s: dict, scale: float) -> dict:
    """Images bilinear (antialiased), GT and masks nearest, disparity values scaled."""
    if scale == 1.0:
        return s
    from PIL import Image

    h, w = s["left"].shape[:2]
    nw, nh = int(round(w * scale)), int(round(h * scale))
    out = dict(s)
    for k in ("left", "right"):
        out[k] = np.asarray(Image.fromarray(s[k]).resize((nw, nh), Image.BILINEAR))

    def nearest(a):
        ys = np.minimum(((np.arange(nh) + 0.5) / scale).astype(int), h - 1)
        xs = np.minimum(((np.arange(nw) + 0.5) / scale).astype(int), w - 1)
        return a[ys][:, xs]

    for k in ("disp", "disp_first", "disp_behind"):
        if k in s:
            out[k] = nearest(s[k]) * scale
    for k in ("valid", "occ", "cls", "material"):
        if k in s:
            out[k] = nearest(s[k])
    return out


def regions(kind: str, s: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{region name: (ground truth, mask)} for one (resized) sample."""
    base = kind.split("-")[0]
    gt, valid = s["disp"], s["valid"]
    if base == "booster":
        valid = valid & (gt > 1.0)
        out = {"All": (gt, valid)}
        if "cls" in s:
            out["Trans"] = (gt, valid & (s["cls"] == 3))
            out["NonTrans"] = (gt, valid & (s["cls"] != 3))
            for c in range(4):
                out[f"class{c}"] = (gt, valid & (s["cls"] == c))
        return out
    if base == "middlebury":
        out = {"All": (gt, valid)}
        if "occ" in s:
            out["NonOcc"] = (gt, valid & s["occ"])
            out["Occ"] = (gt, valid & ~s["occ"])
        return out
    if base in ("eth3d", "kitti", "sceneflow", "transcene"):
        return {"All": (gt, valid & (gt > 0) if base == "kitti" else valid)}
    if base != "clearstereo":
        raise ValueError(
            f"regions: no evaluation protocol for dataset kind {kind!r} (known: booster, middlebury, eth3d, kitti, "
            "sceneflow, transcene, clearstereo)"
        )
    # clearstereo: both labels, split by the material class of the first surface
    out = {}
    for label, key in (("first", "disp_first"), ("behind", "disp_behind")):
        g = s[key]
        v = g > 0
        out[f"{label}/All"] = (g, v)
        out[f"{label}/Trans"] = (g, v & (s["cls"] == 3))
        out[f"{label}/NonTrans"] = (g, v & (s["cls"] != 3))
        for c in range(4):
            out[f"{label}/class{c}"] = (g, v & (s["cls"] == c))
        # and by material template of the first surface (new material classes are told apart by name)
        for name in sorted(set(s.get("material_names", {}).values())):
            ids = [i for i, n in s["material_names"].items() if n == name]
            out[f"{label}/material:{name}"] = (g, v & np.isin(s["material"], ids))
    return out


SPLITS = ("All", "Trans", "NonTrans", "class0", "class1", "class2", "class3", "NonOcc", "Occ")


def region_order(name: str) -> tuple:
    """The documented order of regions in every table, results file and chart: the first-surface label before
    the behind label, then All, Trans, NonTrans, class0-3 (Middlebury: All, NonOcc, Occ), then materials by name."""
    label, _, split = name.rpartition("/")
    material = split.startswith("material:")
    return (("", "first", "behind").index(label) if label in ("", "first", "behind") else 3, material,
            SPLITS.index(split) if split in SPLITS else len(SPLITS), split)  # fmt: skip


def region_group(name: str) -> str:
    """The chart panel a region belongs to: the label (first surface / behind glass) and classes or materials."""
    label, _, split = name.rpartition("/")
    kind = "materials" if split.startswith("material:") else "regions"
    return f"{ {'first': 'first surface', 'behind': 'behind glass'}.get(label, label) }, {kind}" if label else kind


def prediction_stem(name: str) -> str:
    """An item's name as the path of its prediction files: 'Bathroom/im0.png' -> 'Bathroom/im0', '000000/1' stays."""
    head, _, last = name.rpartition("/")
    stem = last.rsplit(".", 1)[0] if last.lower().endswith((".png", ".jpg", ".jpeg", ".pfm", ".npy")) else last
    return f"{head}/{stem}" if head else stem


@dataclass
class EvalSet:
    spec: DataSpec
    iters: int = 32
    resolution: str | None = None
    limit: int | None = None
    save_dir: str | None = None

    def open(self):
        """The dataset, checked (kind, layout, resolution): called before any model is loaded."""
        res = self.resolution or DEFAULT_RESOLUTION.get(self.spec.kind.split("-")[0], "full")
        if res not in SCALES:
            raise LayoutError(f"--resolution: expected one of {', '.join(SCALES)}, got {res!r}")
        return open_dataset(self.spec.kind, self.spec.root)

    def run(self, model, device, progress: bool = False) -> dict:
        from tqdm import tqdm

        from clearstereo.fileio import write_pfm

        base = self.spec.kind.split("-")[0]
        ds = self.open()
        res = self.resolution or DEFAULT_RESOLUTION.get(base, "full")
        n = len(ds) if self.limit is None else min(self.limit, len(ds))
        per_region: dict[str, list] = {}
        per_image = []
        for i in tqdm(range(n), desc=f"eval {self.spec.kind}", disable=not progress):
            s = _resize_sample(ds[i], SCALES[res])
            pred = predict_disparity(model, s["left"], s["right"], self.iters, device)
            if self.save_dir:
                stem = Path(self.save_dir) / self.spec.kind / prediction_stem(s["name"])  # its folders kept, as predict does
                stem.parent.mkdir(parents=True, exist_ok=True)
                write_pfm(stem.with_name(stem.name + ".pfm"), pred)
                save_maps(stem, pred, s["disp"], s["valid"])
            row = {"name": s["name"]}
            for region, (gt, mask) in regions(self.spec.kind, s).items():
                m = image_metrics(pred, gt, mask)
                per_region.setdefault(region, []).append(m)
                row[region] = m
            per_image.append(row)
        keep = METRICS[base]
        summary = {
            r: {k: v for k, v in average(per_region[r]).items() if k in keep or k == "images"} for r in sorted(per_region, key=region_order)
        }
        return {
            "dataset": self.spec.kind,
            "root": str(self.spec.root),
            "resolution": res,
            "iters": self.iters,
            "summary": summary,
            "per_image": per_image,
        }


ERROR_MAP_MAX_PX = 8.0  # error maps saturate here (bad-x thresholds are 1-8 px)


def save_maps(stem: Path, pred: np.ndarray, gt: np.ndarray, valid: np.ndarray) -> None:
    """STEM_disp.png (the prediction, coloured over the ground truth's range) and STEM_error.png (|error|,
    0 to 8 px, black where there is no ground truth)."""
    from clearstereo.colour import colourise
    from clearstereo.fileio import write_png

    v = valid & np.isfinite(gt)
    lo, hi = (float(np.percentile(gt[v], 1)), float(np.percentile(gt[v], 99))) if v.any() else (0.0, max(float(np.nanmax(pred)), 1.0))
    write_png(
        stem.with_name(stem.name + "_disp.png"), colourise(np.where(np.isfinite(pred), np.maximum(pred, 1e-3), 0), lo, max(hi, lo + 1e-3))
    )
    err = np.where(v, np.abs(pred - np.where(v, gt, 0)), 0.0)
    img = colourise(np.minimum(err, ERROR_MAP_MAX_PX) + 1e-3, 0.0, ERROR_MAP_MAX_PX)
    img[~v] = 0
    write_png(stem.with_name(stem.name + "_error.png"), img)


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
            raise ValueError(f"--regions {pat}: matches no region (there are: {', '.join(all_regions)})")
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


def markdown_table(results: list[dict]) -> str:
    """One table per dataset, regions as rows and metrics as columns (the paper's layout)."""
    lines = []
    for r in results:
        base = r["dataset"].split("-")[0]
        cols = METRICS[base]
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


def write_results(results: list[dict], path: str | Path) -> None:
    from clearstereo.fileio import write_json

    write_json(path, {"results": results})
