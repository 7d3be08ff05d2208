"""A model run over a dataset with the paper's protocol: all regions, no disparity cap, per-image averages,
padding to x32, at the reader's evaluation resolution (Booster quarter, the others full); with --save-predictions
each prediction and its maps beside."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from clearstereo.model.inference import predict_disparity
from clearstereo.training.evaluation.regions import region_order, regions
from clearstereo.training.metrics import average, image_metrics
from clearstereo.training.mix import DataSpec
from clearstereo.training.readers import LayoutError, open_dataset, reader

SCALES = {"full": 1.0, "half": 0.5, "quarter": 0.25}


def resize_sample(s: dict, scale: float) -> dict:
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
        res = self.resolution or reader(self.spec.kind).resolution
        if res not in SCALES:
            raise LayoutError(f"--resolution: expected one of {', '.join(SCALES)}, got {res!r}")
        return open_dataset(self.spec.kind, self.spec.root)

    def run(self, model, device, progress: bool = False) -> dict:
        from tqdm import tqdm

        from clearstereo.fileio import write_pfm

        ds = self.open()
        res = self.resolution or reader(self.spec.kind).resolution
        n = len(ds) if self.limit is None else min(self.limit, len(ds))
        per_region: dict[str, list] = {}
        per_image = []
        for i in tqdm(range(n), desc=f"eval {self.spec.kind}", disable=not progress):
            s = resize_sample(ds[i], SCALES[res])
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
        keep = reader(self.spec.kind).metrics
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


def evaluate_sets(model, sets: list[EvalSet], device, iters: int, progress: bool = False) -> list[dict]:
    """The model on every set at `iters` iterations, in eval mode and without gradients: each set's results
    (EvalSet.run). The one loop of `evaluate`, a study's evaluations and training's validation."""
    import torch

    model.eval()
    out = []
    with torch.no_grad():
        for es in sets:
            es.iters = iters
            out.append(es.run(model, device, progress=progress))
    return out


def save_maps(stem: Path, pred: np.ndarray, gt: np.ndarray, valid: np.ndarray) -> None:
    """STEM_disp.png (the prediction, coloured over the ground truth's range) and STEM_error.png (|error|,
    0 to 8 px, black where there is no ground truth), each with a colour bar below that states its range."""
    from clearstereo.colour import colourise, with_colour_bar
    from clearstereo.fileio import write_png

    v = valid & np.isfinite(gt)
    lo, hi = (float(np.percentile(gt[v], 1)), float(np.percentile(gt[v], 99))) if v.any() else (0.0, max(float(np.nanmax(pred)), 1.0))
    hi = max(hi, lo + 1e-3)
    disp = colourise(np.where(np.isfinite(pred), np.maximum(pred, 1e-3), 0), lo, hi)
    write_png(stem.with_name(stem.name + "_disp.png"), with_colour_bar(disp, lo, hi, "disparity px (the truth's range)"))
    err = np.where(v, np.abs(pred - np.where(v, gt, 0)), 0.0)
    img = colourise(np.minimum(err, ERROR_MAP_MAX_PX) + 1e-3, 0.0, ERROR_MAP_MAX_PX)
    img[~v] = 0
    write_png(stem.with_name(stem.name + "_error.png"), with_colour_bar(img, 0.0, ERROR_MAP_MAX_PX, "|error| px, black = no truth"))
