"""`clearstereo stats`: what a dataset holds, as numbers (JSON) and one figure (PNG): class and material pixel
shares, disparity histograms per class and label, layers per pixel, object and material counts, image
brightness and clipping."""

from __future__ import annotations

import collections
from pathlib import Path

import numpy as np

from clearstereo import figures, sample_format
from clearstereo.colour import CLASS_COLOURS, LUMA
from clearstereo.dataset.check import add_placements, room_records
from clearstereo.groundtruth.compute import material_template
from clearstereo.materials.spec import BOOSTER_CLASSES

CLIPPED, BLACK = 254, 10  # 8-bit sRGB: a channel at or above CLIPPED is saturated; luminance below BLACK is black
DISP_BINS = 32
# Disparities are counted as they stream past in fine bins of FINE_PX (a power of two: v / FINE_PX is exact),
# up to FINE_MAX_PX (beyond: the last bin); the figure's DISP_BINS bins are whole runs of fine bins ending at the
# 99.5th percentile rounded up to a whole run, so their counts are exact sums and no sample is held in memory.
FINE_PX = 1 / 16
FINE_MAX_PX = 4096


def _fine_counts(values: np.ndarray) -> np.ndarray:
    bins = np.minimum((values.astype(np.float64) / FINE_PX).astype(np.int64), int(FINE_MAX_PX / FINE_PX) - 1)
    return np.bincount(bins, minlength=int(FINE_MAX_PX / FINE_PX))


def _coarse(fine: dict, bins: int = DISP_BINS) -> tuple[np.ndarray, dict]:
    """(edges, {key: counts}) of `bins` equal bins from 0 to the 99.5th percentile of every fine count together
    (rounded up to a whole number of fine bins a bin); what lies beyond is counted in the last bin."""
    total = sum(fine.values())
    n = int(total.sum())
    if n == 0:
        return np.linspace(0.0, 1.0, bins + 1), {k: [0] * bins for k in fine}
    top = int(np.searchsorted(np.cumsum(total), 0.995 * n)) + 1  # fine bins up to the percentile
    run = max(1, -(-top // bins))
    edges = np.arange(bins + 1) * run * FINE_PX
    out = {}
    for k, f in fine.items():
        head = f[: bins * run].reshape(bins, run).sum(1)
        head[-1] += f[bins * run :].sum()
        out[k] = head.tolist()
    return edges, out


def dataset_stats(root: Path, progress: bool = False) -> dict:
    """One pass over the samples, each read and let go (a dataset of any size in constant memory)."""
    from tqdm import tqdm

    folders = sample_format.sample_folders(root)
    if not folders:
        raise ValueError(f"{root}: no samples under scenes/")
    class_px, material_px = collections.Counter(), collections.Counter()
    families, placed, templates = collections.Counter(), collections.Counter(), collections.Counter()
    designs, not_round = collections.Counter(), 0
    fine = {f"{label}/class{c}": np.zeros(int(FINE_MAX_PX / FINE_PX), np.int64) for label in ("first", "behind") for c in BOOSTER_CLASSES}
    layers_hist, brightness, clipped, black, total, rooms = collections.Counter(), [], 0, 0, 0, {}
    for folder in tqdm(folders, desc=f"stats {Path(root).name}", unit="sample", disable=not progress):
        meta = sample_format.read(folder, "meta")
        keys = ("left", "disp_left", "disp_left_behind", "class_left", "material_left", "scene")
        s = {
            "meta": meta,
            **sample_format.load(folder, keys + (("disp_left_layers",) if "layers" in sample_format.stored(meta)[1] else ())),
        }
        cls, mat = s["class_left"], s["material_left"]
        for c, n in zip(*np.unique(cls, return_counts=True)):
            class_px[int(c)] += int(n)
        names = {int(k): v["template"] for k, v in s["meta"].get("materials", {}).items()}
        for m, n in zip(*np.unique(mat, return_counts=True)):
            if m:
                material_px[names.get(int(m), f"id{int(m)}")] += int(n)
        for c in BOOSTER_CLASSES:
            for label, d in (("first", s["disp_left"]), ("behind", s["disp_left_behind"])):
                fine[f"{label}/class{c}"] += _fine_counts(d[(cls == c) & (d > 0)])
        if "disp_left_layers" in s:  # (left out: render --labels)
            n_layers = (s["disp_left_layers"]["disp"] > 0).sum(0)
            for k, n in zip(*np.unique(n_layers, return_counts=True)):
                layers_hist[int(k)] += int(n)
        for obj in s["scene"]["objects"]:
            families[obj["family"]] += 1
            templates[material_template(obj["material"])] += 1
        placed.update(o["family"] for o in placed_objects(s["scene"]["objects"]))
        add_placements(rooms, room_records(s["scene"]))
        for design, revolved in transparent_designs(s["scene"]):
            designs[design] += 1
            not_round += not revolved
        img = s["left"].astype(np.float64)
        lum = img @ LUMA
        brightness.append(float(lum.mean() / 255.0))
        clipped += int((img >= CLIPPED).any(axis=2).sum())
        black += int((lum < BLACK).sum())
        total += lum.size
    hit = sum(n for c, n in class_px.items() if c != sample_format.NO_CLASS)
    edges, hist = _coarse(fine)
    return {
        "samples": len(folders),
        "pixels": total,
        "class_pixel_share": {f"{c} {BOOSTER_CLASSES.get(c, 'nothing')}": n / total for c, n in sorted(class_px.items())},
        "class_pixel_share_of_hits": {str(c): n / hit for c, n in sorted(class_px.items()) if c != sample_format.NO_CLASS} if hit else {},
        "material_pixel_share": {k: n / total for k, n in sorted(material_px.items(), key=lambda kv: -kv[1])},
        "disparity_bin_edges": edges.tolist(),
        "disparity_histograms": hist,
        "layers_per_pixel": {str(k): n for k, n in sorted(layers_hist.items())},
        "object_families": dict(sorted(families.items())),  # every object of scene.json: walls, lights and parts too
        "objects_per_sample": sum(families.values()) / len(folders),
        "placed_families": dict(sorted(placed.items())),  # the things placed: one per compound object of a sampled family
        "placed_per_sample": sum(placed.values()) / len(folders),
        "material_templates": dict(sorted(templates.items())),
        # the glass and clear plastic placed, by design (an object family's kind), and the share not round
        "transparent_designs": dict(sorted(designs.items(), key=lambda kv: (-kv[1], kv[0]))),
        "transparent_objects": sum(designs.values()),
        "not_revolved_share": not_round / max(sum(designs.values()), 1),
        "brightness_mean": float(np.mean(brightness)),
        "brightness_per_image": brightness,
        "clipped_share": clipped / total,
        "near_black_share": black / total,
        "placements": rooms,  # features asked for and how often they fitted (a room's glass door)
    }


def placed_objects(objects: list[dict]) -> list[dict]:
    """The things a layout placed, one object each (a glass with its liquid and label is one, named by the glass;
    walls, furniture, lights and a .blend world's own triangles are not things placed)."""
    from clearstereo.groundtruth.intersect import compound_of
    from clearstereo.scenes.description.families import FAMILIES

    names = {o["name"] for o in objects}
    return [o for o in objects if o["family"] in FAMILIES and compound_of(o["name"], names) == o["name"]]


def transparent_designs(scene: dict) -> list[tuple[str, bool]]:
    """(design, round) of each glass or clear plastic thing a scene (scene.json's dict) places: the kind of an
    object of a glass family (`@family(..., glass=True)`), and whether it is a body of revolution (the family's
    record in scene.info["designs"] says; families that record none draw only round ones)."""
    import re

    from clearstereo.scenes.description.families import glass_families

    names = "|".join(sorted(glass_families(), key=len, reverse=True))
    pattern = re.compile(rf"(?:^|_)({names})\d+_(.+)$")
    recorded = scene.get("info", {}).get("designs", {})
    out = []
    for o in placed_objects(scene["objects"]):
        m = pattern.search(o["name"])
        if m:
            out.append((m.group(2), bool(recorded.get(m.group(2), {}).get("revolved", True))))
    return out


def stats_figure(stats: dict, out: Path) -> Path:
    return figures.save(stats_plot(stats), out)


def stats_plot(stats: dict):
    """The stats figure (matplotlib): class and material shares, disparity histograms, layers, families, brightness."""

    fig, ax = figures.pyplot().subplots(2, 3, figsize=(16, 9))
    shares = stats["class_pixel_share"]
    ax[0, 0].barh([k.split("/")[0] for k in shares][::-1], [100 * v for v in shares.values()][::-1], color="#4c72b0")
    ax[0, 0].set(title="pixels per Booster class\n(first surface)", xlabel="% of pixels")
    mats = dict(list(stats["material_pixel_share"].items())[:12])
    ax[0, 1].barh(list(mats)[::-1], [100 * v for v in mats.values()][::-1], color="#55a868")
    ax[0, 1].set(title="pixels per material template\n(top 12)", xlabel="% of pixels")
    edges = np.asarray(stats["disparity_bin_edges"])
    centres = (edges[:-1] + edges[1:]) / 2
    hists = stats["disparity_histograms"]
    for key, counts in hists.items():
        label, c = key.split("/")
        # behind glass differs from the first surface only where a class's pixels are seen through: drawn only then
        if sum(counts) and (label == "first" or counts != hists.get(f"first/{c}")):
            colour = CLASS_COLOURS[int(c[-1])] / 255
            # empty bins are gaps, not drops to a log axis' floor (a spike down at every empty bin)
            shown = np.where(np.asarray(counts) > 0, np.asarray(counts, float), np.nan)
            ax[0, 2].plot(centres, shown, label=f"{label} {c}", color=colour, linestyle="-" if label == "first" else "--")
    ax[0, 2].set(title="disparity per class and label\n(dashed: behind glass, where it differs)", xlabel="disparity (px)")
    ax[0, 2].set(ylabel="pixels", yscale="log")
    ax[0, 2].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    layers = stats["layers_per_pixel"]
    ax[1, 0].bar([int(k) for k in layers], list(layers.values()), color="#8172b2")
    ax[1, 0].set(title="surfaces crossed per pixel (layers)", xlabel="layers", ylabel="pixels", yscale="log")
    ax[1, 0].xaxis.get_major_locator().set_params(integer=True)
    fams = stats.get("placed_families", stats["object_families"])
    ax[1, 1].barh(list(fams)[::-1], list(fams.values())[::-1], color="#c44e52")
    per = stats.get("placed_per_sample", stats["objects_per_sample"])
    ax[1, 1].set(title=f"things placed per family\n({per:.1f} per sample; room, lights and parts not counted)", xlabel="objects")
    ax[1, 2].hist(stats["brightness_per_image"], bins=20, color="#dd8452")
    ax[1, 2].set(
        title=f"image brightness\n(clipped {100 * stats['clipped_share']:.1f} %, near black {100 * stats['near_black_share']:.1f} %)",
        xlabel="mean sRGB luminance",
        ylabel="images",
    )
    ax[1, 2].yaxis.get_major_locator().set_params(integer=True)
    for a in ax.ravel():
        a.tick_params(labelsize=8)
    fig.suptitle(f"{stats['samples']} samples")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return fig
