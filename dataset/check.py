"""Validation of dataset samples: files, shapes, dtypes, and the geometric/photometric consistency of the GT."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.fileio import read_json
from clearstereo.render.backends import pinned_options
from clearstereo.sample_format import NO_CLASS, SAMPLE_FILES, VISIBLE

LR_TOLERANCE_PX = 1.0  # left/right disparity agreement at corresponding points
LR_MIN_AGREEMENT = 0.97  # share of visible pixels that must agree (interpolation fails only at edges)
# Photometric check on visible matte pixels: the median |left - warped right| (sRGB in [0, 1]) must be no larger
# than with the disparity shifted by 1 or 2 px: the ground truth must be the best alignment nearby. A relative
# test, because render noise at low spp sets the error floor; a wrong warp is beaten by a shifted one wherever
# there is texture.
PHOTO_SLACK = 0.002
PHOTO_REL_SLACK = 0.05  # at low spp, auto exposure and dim rooms, noise sets a floor that shifts move at random
PHOTO_SHIFTS = (-2.0, -1.0, 1.0, 2.0)
PHOTO_MIN_PIXELS = 30
PHOTO_MIN_GRADIENT = 0.01  # sRGB units per pixel: where there is texture to align


def load_sample(folder: Path) -> dict:
    return sample_format.load(folder, [f.key for f in sample_format.FILES if f.key not in ("scene", "meta")])


def sample_right_at(right: np.ndarray, disp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear lookup of `right` (H, W[, C]) at x - disp along each row; returns values and an in-bounds mask.
    Pixel centres sit at integer + 0.5 in both images, so the shift is exactly the disparity."""
    h, w = disp.shape
    x = np.arange(w, dtype=np.float64)[None, :] - disp
    ok = (x >= 0) & (x <= w - 1)
    x0 = np.clip(np.floor(x).astype(int), 0, w - 2)
    f = np.clip(x - x0, 0, 1)
    rows = np.arange(h)[:, None]
    a, b = right[rows, x0].astype(np.float64), right[rows, x0 + 1].astype(np.float64)
    if right.ndim == 3:
        f = f[..., None]
    return a * (1 - f) + b * f, ok


def photometric_error(left: np.ndarray, right: np.ndarray, disp: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """Median |left - right warped by disp| on `mask`, and the smallest of the same with disp shifted. The
    median difference between the views is taken out first: on a smooth shading gradient (a lamp's fall-off on
    a plain wall) a small brightness offset between the views (each denoised on its own) would otherwise look
    like a shift, while a wrong warp of real texture is not an offset."""

    def med(d):
        warped, _ = sample_right_at(right, d)
        diff = (warped - left.astype(np.float64)).mean(axis=2)[mask]
        return float(np.median(np.abs(diff - np.median(diff))) / 255.0)

    return med(disp), min(med(disp + o) for o in PHOTO_SHIFTS)


def _box3(img: np.ndarray) -> np.ndarray:
    """The 3x3 mean of an image (edges repeated), in float."""
    a = np.pad(img.astype(np.float64), ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = img.shape[:2]
    return sum(a[i : i + h, j : j + w] for i in range(3) for j in range(3)) / 9.0


def _textured(img: np.ndarray) -> np.ndarray:
    """Pixels with horizontal detail (|d lum / dx| over PHOTO_MIN_GRADIENT): only there does a shifted warp
    differ from the true one. A white wall or a melamine top aligns as well 1 px off as at the truth."""
    lum = img.astype(np.float64).mean(axis=2) / 255.0
    gx = np.zeros_like(lum)
    gx[:, 1:-1] = np.abs(lum[:, 2:] - lum[:, :-2]) / 2
    return gx > PHOTO_MIN_GRADIENT


def _interior(mask: np.ndarray, disp: np.ndarray, max_step: float = 0.5) -> np.ndarray:
    """Pixels of `mask` whose 4-neighbours are in the mask and have nearly the same disparity."""
    m = mask.copy()
    m[0, :] = m[-1, :] = m[:, 0] = m[:, -1] = False
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        nb_mask = np.roll(mask, (dy, dx), (0, 1))
        nb = np.roll(disp, (dy, dx), (0, 1))
        m &= nb_mask & (np.abs(nb - disp) < max_step)
    return m


def _read_checked(folder: Path) -> tuple[list[str], dict | None]:
    """(problems that make the sample incomplete or unreadable, its loaded files when there are none)."""
    from clearstereo.scenes.description.scene import scene_from_dict

    folder = Path(folder)
    missing = [f for f in SAMPLE_FILES if not (folder / f).is_file()]
    if missing:
        return [f"missing {', '.join(missing)}"], None
    try:
        s = sample_format.load(folder)
        for key in ("scene", "meta"):
            if not isinstance(s[key], dict) or not s[key]:
                return [f"{sample_format.BY_KEY[key].name}: expected a non-empty JSON object"], None
        scene_from_dict(s["scene"], str(folder / "scene.json"))
    except ValueError as e:
        return [" ".join(str(e).split())], None
    problems = sample_format.problems_of_arrays(s)
    problems += _illumination_problems(folder, s)
    return problems, (None if problems else s)


def _illumination_problems(folder: Path, s: dict) -> list[str]:
    """Each further illumination (meta.json 'illuminations') has its two views, readable and of the sample's size."""
    out = []
    for k in range(1, sample_format.illumination_count(s["meta"])):
        d = sample_format.illumination_dir(folder, k)
        for view in ("left", "right"):
            f = d / f"{view}.png"
            try:
                img = sample_format.read(d, view)
            except (OSError, ValueError):
                out.append(
                    f"{f.relative_to(folder)}: missing or unreadable (illumination {k} of {sample_format.illumination_count(s['meta'])})"
                )
                continue
            if img.shape != s["left"].shape:
                out.append(
                    f"{f.relative_to(folder)}: {img.shape[1]}x{img.shape[0]}, expected the sample's {s['left'].shape[1]}x{s['left'].shape[0]}"
                )
    if sample_format.illumination_count(s["meta"]) > 1 and not (folder / sample_format.ILLUMINATIONS_JSON).is_file():
        out.append(f"missing {sample_format.ILLUMINATIONS_JSON}")
    return out


def quick_problems(folder: Path) -> list[str]:
    """What makes a sample incomplete or unreadable (empty = it counts as done): every file present and
    readable, JSON files holding objects, scene.json a valid scene, arrays of the sizes calib.json gives."""
    return _read_checked(folder)[0]


def complete_sample(folder: Path) -> dict | None:
    """The sample's loaded files when it is complete and readable (as `quick_problems` judges), else None."""
    problems, s = _read_checked(folder)
    return None if problems else s


def check_sample(folder: Path) -> list[str]:
    """Problems found in one sample folder (empty = good)."""
    problems, s = _read_checked(folder)
    return problems or consistency_problems(s)


def consistency_problems(s: dict) -> list[str]:
    """Geometric and photometric consistency of a complete sample's ground truth (its loaded files)."""
    problems: list[str] = []
    fx, baseline = float(s["calib"]["fx"]), float(s["calib"]["baseline"])
    for k in ("disp_left", "disp_right", "disp_left_behind", "depth_left"):
        if not np.isfinite(s[k]).all() or (s[k] < 0).any():
            problems.append(f"{k}: values must be finite and >= 0")
    if not np.isin(s["occ_left"], (0, VISIBLE)).all():
        problems.append("occ_left: values must be 0 or 255")
    if not np.isin(s["class_left"], (0, 1, 2, 3, NO_CLASS)).all():
        problems.append("class_left: values must be 0-3 or 255")
    if problems:
        return problems

    dl, dr, db, z = s["disp_left"], s["disp_right"], s["disp_left_behind"], s["depth_left"]
    hit = z > 0
    if (hit != (dl > 0)).any() or (hit != (s["class_left"] != NO_CLASS)).any() or (hit != (s["instance_left"] > 0)).any():
        problems.append("depth, disparity, class and instance maps disagree on which pixels hit a surface")
    lay = s["disp_left_layers"]
    ld = lay["disp"]
    valid = ld > 0
    last = np.where(valid.any(0), ld[np.maximum(valid.sum(0) - 1, 0), np.arange(ld.shape[1])[:, None], np.arange(ld.shape[2])], 0)
    if not np.array_equal(ld[0], dl):
        problems.append("disp_left_layers: layer 0 differs from disp_left")
    elif (db > 0).any() and not np.array_equal(last[db > 0], db[db > 0]):
        problems.append("disp_left_layers: the last layer differs from disp_left_behind")
    elif (valid[1:] & ~valid[:-1]).any() or (np.diff(np.where(valid, ld, 0), axis=0)[valid[1:]] > 0).any():
        problems.append("disp_left_layers: layers must be contiguous and ordered near to far")
    table = s["meta"].get("materials", {})
    mat = s["material_left"]
    if (hit != (mat > 0)).any():
        problems.append("material_left disagrees with the depth on which pixels hit a surface")
    elif mat.max(initial=0) > len(table):
        problems.append(f"material_left: id {int(mat.max())} is not in meta.json materials ({len(table)} entries)")
    else:
        cls = np.array([NO_CLASS] + [table[str(i)]["class"] for i in range(1, len(table) + 1)], np.uint8)
        if (cls[mat] != s["class_left"]).any():
            problems.append("material_left: the classes of its materials (meta.json) disagree with class_left")
    expected = np.where(hit, fx * baseline / np.where(hit, z, 1), 0)
    if np.abs(dl - expected).max(initial=0) > 1e-4 * max(1.0, float(dl.max(initial=0))):
        problems.append("disp_left != fx * baseline / depth_left")
    opaque = hit & (s["class_left"] != 3)
    if (np.abs(db - dl)[opaque] > 1e-6).any():
        problems.append("disp_left_behind differs from disp_left on non-transparent pixels")
    both = (db > 0) & hit
    if (db[both] > dl[both] * (1 + 1e-6) + 1e-6).any():
        problems.append("disp_left_behind is nearer than the first surface")

    vis = s["occ_left"] == VISIBLE
    if vis.any():
        dr_at, ok = sample_right_at(dr, dl)
        inner = _interior(vis, dl) & ok
        core = _interior(inner, dl)  # two pixels in: no pixel whose footprint straddles a silhouette
        if inner.sum() >= 10:
            agree = (np.abs(dr_at - dl) < LR_TOLERANCE_PX)[inner].mean()
            if agree < LR_MIN_AGREEMENT:
                problems.append(f"left-right disparity consistency: {agree:.1%} of visible pixels agree within {LR_TOLERANCE_PX} px")
        left, right = s["left"], s["right"]
        if s["meta"].get("sensor"):  # a camera's noise, each view its own: compare 3x3 means (noise / 3, texture kept)
            left, right = _box3(left), _box3(right)
        matte = core & (s["class_left"] == 0) & _textured(left)
        if matte.sum() >= PHOTO_MIN_PIXELS:
            err, off = photometric_error(left, right, dl, matte)
            if err > off + max(PHOTO_SLACK, PHOTO_REL_SLACK * err):
                problems.append(
                    f"photometric: median |left - warped right| = {err:.3f} on textured matte pixels, but {off:.3f} with the "
                    f"disparity shifted by 1-2 px (the ground truth should align best)"
                )
    return problems


def provenance_problems(folder: Path, meta: dict, manifest: dict) -> list[str]:
    """Whether the sample in `folder` is the dataset's sample of that index: the index, dataset seed and preset
    its meta.json records against the folder's name and the manifest's config (a field a sample of an older
    version lacks is not compared)."""
    config = manifest.get("config") or {}
    out = []
    if "index" in meta and f"{int(meta['index']):06d}" != Path(folder).name:
        out.append(f"meta.json: sample {int(meta['index']):06d} of its dataset, in folder {Path(folder).name} (a copy?)")
    if "dataset_seed" in meta and "seed" in config and meta["dataset_seed"] != config["seed"]:
        out.append(
            f"meta.json: made with dataset seed {meta['dataset_seed']}, the manifest's is {config['seed']} (another dataset's sample)"
        )
    if meta.get("preset") is not None and config.get("preset") is not None and meta["preset"] != config["preset"]:
        out.append(f"meta.json: made with preset {meta['preset']}, the manifest's is {config['preset']} (another dataset's sample)")
    return out


def check_dataset(root: Path) -> dict[str, list[str]]:
    """{sample name: problems} for every bad sample, plus dataset-level problems under 'manifest.json'."""
    root = Path(root)
    bad: dict[str, list[str]] = {}
    if not (root / "manifest.json").is_file():
        bad["manifest.json"] = ["missing"]
        manifest = None
    else:
        try:
            manifest = read_json(root / "manifest.json")
        except ValueError as e:
            bad["manifest.json"] = [str(e)]
            manifest = None
    folders = sample_format.sample_folders(root)
    complete = 0
    worlds = _worlds(manifest)
    for folder in folders:
        problems, s = _read_checked(folder)
        if not problems and manifest is not None:
            problems = provenance_problems(folder, s["meta"], manifest)
        complete += not problems
        problems = problems or consistency_problems(s) + _world_problems(s, worlds)
        if problems:
            bad[folder.name] = problems
    if manifest is not None:
        found = {int(f.name) for f in folders}
        missing = sorted(set(range(int(manifest.get("num_scenes", 0)))) - found)
        problems = []
        if missing:
            problems.append(f"{len(missing)} of {manifest['num_scenes']} samples missing (first: {missing[0]:06d})")
        if "samples_present" in manifest and manifest["samples_present"] != complete:
            problems.append(
                f"records {manifest['samples_present']} samples present, {complete} complete ones are on disk (--repair recounts)"
            )
        if problems:
            bad["manifest.json"] = problems
    return bad


def _worlds(manifest: dict | None) -> dict[str, set[str]]:
    """{file name: the hashes its samples may have}: the user's .blend when the dataset was started and the
    dataset's own copy of it (which a moved dataset renders from)."""
    rec = ((manifest or {}).get("user_files") or {}).get("world.blend")
    return {rec["file"]: {rec["sha256"], rec.get("copy_sha256")}} if isinstance(rec, dict) and "sha256" in rec else {}


def _world_problems(s: dict, worlds: dict[str, set[str]]) -> list[str]:
    world = s["scene"].get("info", {}).get("world")
    if not worlds or not isinstance(world, dict):
        return []
    ((name, hashes),) = worlds.items()
    if world.get("sha256") in hashes:
        return []
    started = sorted(h for h in hashes if h)[0]
    return [f"scene.json: made from another version of {name} (sha256 {world.get('sha256')}; the dataset was started with {started})"]


def renderer_mix(root: Path) -> dict[str, int]:
    """{backend and the options it pins (Mitsuba's variant, Cycles' device): sample count}: more than one entry
    means the images were made differently."""
    counts: dict[str, int] = {}
    for folder in sample_format.sample_folders(root):
        try:
            r = read_json(folder / "meta.json").get("renderer", {})
        except (ValueError, AttributeError):
            continue
        key = " ".join(str(r.get(k)) for k in ("backend", *pinned_options(r.get("backend"))) if r.get(k) is not None)
        counts[key] = counts.get(key, 0) + 1
    return counts


def placements(root: Path) -> dict[str, dict]:
    """What the layouts were asked to place and could not: {feature: {"asked", "placed", "not placed": {why: n}}}
    from each scene.json's `info.room` records (a glass door asked with probability 1 that did not fit says why)."""
    out: dict[str, dict] = {}
    for folder in sample_format.sample_folders(root):
        try:
            info = read_json(folder / "scene.json").get("info", {}).get("room") or {}
        except (ValueError, AttributeError):
            continue
        for feature, rec in info.items():
            if isinstance(rec, dict) and "placed" in rec:
                entry = out.setdefault(feature, {"asked": 0, "placed": 0, "not placed": {}})
                entry["asked"] += 1
                if rec["placed"]:
                    entry["placed"] += 1
                else:
                    entry["not placed"][rec["why"]] = entry["not placed"].get(rec["why"], 0) + 1
    return out
