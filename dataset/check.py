"""Validation of dataset samples: files, shapes, dtypes, and the geometric/photometric consistency of the GT."""

from __future__ import annotations

import collections
import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from clearstereo import sample_format
from clearstereo.fileio import read_json
from clearstereo.render.backends import pinned_options
from clearstereo.sample_format import NO_CLASS, VISIBLE

LR_TOLERANCE_PX = 1.0  # left/right disparity agreement at corresponding points
LR_MIN_AGREEMENT = 0.97  # share of visible pixels that must agree (interpolation fails only at edges)
# Photometric check on textured matte pixels seen by both cameras: the ground truth must align the views better
# than the disparity shifted by 1 or 2 px (the median |left - warped right|, sRGB in [0, 1]). A relative test,
# since render noise at low spp sets the error floor. A shift counts as better only beyond PHOTO_SIGMAS standard
# errors of the gain (a bootstrap over PHOTO_TILE-pixel tiles: noise and texture are correlated within a tile),
# and a sample is judged only where the test has the power: with the right view moved by 1 px either way, it
# must find the move (too little texture, or too much noise, and the sample is unjudged, not good).
PHOTO_SHIFTS = (-2, -1, 1, 2)
PHOTO_MIN_PIXELS = 30
PHOTO_MIN_GRADIENT = 0.01  # sRGB units per pixel: where there is texture to align
# Only where the texture lies inside one surface: every pixel within PHOTO_SURFACE_RADIUS (plus 1 for the 3x3
# mean of a sensor's images) of the same object and material, so an outline against the table or a label's edge
# (whose right-view pixels mix two surfaces at two disparities) is not taken for misalignment.
PHOTO_SURFACE_RADIUS = 1
PHOTO_SIGMAS = 3.0
PHOTO_TILE = 4
PHOTO_RESAMPLES = 64
PHOTO_MAX_PIXELS = 8000  # judged pixels kept for the bootstrap (whole tiles, evenly spread): its cost bounded


def load_sample(folder: Path) -> dict:
    """The sample's arrays and calib.json (the files its meta.json says it holds)."""
    meta = read_json(Path(folder) / "meta.json")
    return sample_format.load(folder, [k for k in sample_format.keys_of(meta) if k not in ("scene", "meta")])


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
    """Median |left - right warped by disp| on `mask`, and the smallest of the same with disp shifted."""
    r = _residuals(left, right, disp, mask, (0, *PHOTO_SHIFTS))
    return float(np.median(r[0])), float(min(np.median(r[o]) for o in PHOTO_SHIFTS))


def _residuals(left, right, disp, mask, offsets) -> dict[int, np.ndarray]:
    """{offset: |left - right warped by disp + offset| on `mask`}. The median difference between the views is
    taken out first: on a smooth shading gradient (a lamp's fall-off on a plain wall) a small brightness offset
    between the views (each denoised on its own) would otherwise look like a shift; a wrong warp is not one."""
    out = {}
    for o in offsets:
        warped, _ = sample_right_at(right, disp + o)
        diff = (warped - left.astype(np.float64)).mean(axis=2)[mask]
        out[o] = np.abs(diff - np.median(diff)) / 255.0
    return out


def photometric_test(left: np.ndarray, right: np.ndarray, disp: np.ndarray, mask: np.ndarray) -> dict[int, tuple[float, float]]:
    """For the ground truth (0) and for the right view moved by 1 px either way (-1, +1, as a wrong label would
    be): {centre: (gain of the best PHOTO_SHIFTS shift over it, its standard error)}; a positive gain means a
    shift aligns better. Errors from PHOTO_RESAMPLES bootstrap resamples of PHOTO_TILE-pixel tiles (a fixed
    seed: the same sample gets the same verdict)."""
    ys, xs = np.nonzero(mask)
    tile = (ys // PHOTO_TILE) * (mask.shape[1] // PHOTO_TILE + 1) + xs // PHOTO_TILE
    tiles, inv = np.unique(tile, return_inverse=True)
    if len(ys) > PHOTO_MAX_PIXELS:  # every k-th tile
        keep = np.isin(inv, np.arange(len(tiles))[:: -(-len(ys) // PHOTO_MAX_PIXELS)])
        sub = np.zeros_like(mask)
        sub[ys[keep], xs[keep]] = True
        return photometric_test(left, right, disp, sub)
    centres = (0, -1, 1)
    offsets = sorted({c + o for c in centres for o in (0, *PHOTO_SHIFTS)})
    r = _residuals(left, right, disp, mask, offsets)

    def gains(idx):
        med = {o: np.median(r[o][idx]) for o in offsets}
        return [med[c] - min(med[c + o] for o in PHOTO_SHIFTS) for c in centres]

    rng = np.random.default_rng(0)
    boot = []
    for _ in range(PHOTO_RESAMPLES):
        counts = np.bincount(rng.integers(0, len(tiles), len(tiles)), minlength=len(tiles))
        boot.append(gains(np.repeat(np.arange(len(ys)), counts[inv])))
    se = np.std(boot, axis=0, ddof=1)
    return {c: (float(g), float(e)) for c, g, e in zip(centres, gains(slice(None)), se)}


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


def _inside_surfaces(instance: np.ndarray, material: np.ndarray, radius: int) -> np.ndarray:
    """Pixels whose (2 radius + 1)^2 neighbourhood is one object of one material (image borders excluded)."""
    h, w = instance.shape
    if radius <= 0:
        return np.ones((h, w), bool)
    key = instance.astype(np.int64) * 65536 + material.astype(np.int64)
    ok = np.zeros((h, w), bool)
    if h <= 2 * radius or w <= 2 * radius:
        return ok
    inner = key[radius : h - radius, radius : w - radius]
    same = np.ones_like(inner, bool)
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            same &= key[radius + dy : h - radius + dy, radius + dx : w - radius + dx] == inner
    ok[radius : h - radius, radius : w - radius] = same
    return ok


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
    try:  # what the sample holds (its storage and labels) is in its meta.json, read once, first
        meta, meta_error = (read_json(folder / "meta.json") if (folder / "meta.json").is_file() else None), None
    except ValueError as e:
        meta, meta_error = None, e
    held = meta if isinstance(meta, dict) else {}
    missing = [f for f in sample_format.names_of(held) if not (folder / f).is_file()]
    if missing:
        return [f"missing {', '.join(missing)}"], None
    try:
        s = sample_format.load(folder, [k for k in sample_format.keys_of(held) if k != "meta"])
        if meta_error is not None:  # named after the other files, as when meta.json was read with them (last)
            raise meta_error
        s["meta"] = meta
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


def consistency_problems(s: dict, unjudged: list | None = None) -> list[str]:
    """Geometric and photometric consistency of a complete sample's ground truth (its loaded files); why the
    photometric test could not judge it is appended to `unjudged`."""
    problems: list[str] = []
    fx, baseline = float(s["calib"]["fx"]), float(s["calib"]["baseline"])
    for k in ("disp_left", "disp_right", "disp_left_behind", "depth_left"):
        if k in s and (not np.isfinite(s[k]).all() or (s[k] < 0).any()):
            problems.append(f"{k}: values must be finite and >= 0")
    if not np.isin(s["occ_left"], (0, VISIBLE)).all():
        problems.append("occ_left: values must be 0 or 255")
    if not np.isin(s["class_left"], (0, 1, 2, 3, NO_CLASS)).all():
        problems.append("class_left: values must be 0-3 or 255")
    if problems:
        return problems

    # (depth, the right disparity and the layers may have been left out: render --labels)
    dl, db = s["disp_left"], s["disp_left_behind"]
    z = s.get("depth_left")
    hit = dl > 0 if z is None else z > 0
    if (hit != (dl > 0)).any() or (hit != (s["class_left"] != NO_CLASS)).any() or (hit != (s["instance_left"] > 0)).any():
        problems.append("depth, disparity, class and instance maps disagree on which pixels hit a surface")
    if "disp_left_layers" in s:
        problems += _layer_problems(s["disp_left_layers"]["disp"], dl, db)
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
    if z is not None:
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
        dr_at, ok = sample_right_at(s.get("disp_right", dl), dl)
        inner = _interior(vis, dl) & ok
        core = _interior(inner, dl)  # two pixels in: no pixel whose footprint straddles a silhouette
        if inner.sum() >= 10 and "disp_right" in s:
            agree = (np.abs(dr_at - dl) < LR_TOLERANCE_PX)[inner].mean()
            if agree < LR_MIN_AGREEMENT:
                problems.append(f"left-right disparity consistency: {agree:.1%} of visible pixels agree within {LR_TOLERANCE_PX} px")
        problem = _photometric_problem(s, core, unjudged)
        if problem:
            problems.append(problem)
    elif unjudged is not None:
        unjudged.append("no pixel seen by both cameras")
    return problems


def _layer_problems(ld: np.ndarray, dl: np.ndarray, db: np.ndarray) -> list[str]:
    valid = ld > 0
    last = np.where(valid.any(0), ld[np.maximum(valid.sum(0) - 1, 0), np.arange(ld.shape[1])[:, None], np.arange(ld.shape[2])], 0)
    if not np.array_equal(ld[0], dl):
        return ["disp_left_layers: layer 0 differs from disp_left"]
    if (db > 0).any() and not np.array_equal(last[db > 0], db[db > 0]):
        return ["disp_left_layers: the last layer differs from disp_left_behind"]
    if (valid[1:] & ~valid[:-1]).any() or (np.diff(np.where(valid, ld, 0), axis=0)[valid[1:]] > 0).any():
        return ["disp_left_layers: layers must be contiguous and ordered near to far"]
    return []


def _photometric_problem(s: dict, core: np.ndarray, unjudged: list | None) -> str | None:
    """The photometric test of `consistency_problems` on the textured matte pixels inside surfaces (`core`: two
    pixels in from silhouettes and disparity steps). Where a 1-px error would go unseen, the sample is unjudged."""
    left, right = s["left"], s["right"]
    sensor = bool(s["meta"].get("sensor"))
    if sensor:  # a camera's noise, each view its own: compare 3x3 means (noise / 3, texture kept)
        left, right = _box3(left), _box3(right)
    inside = _inside_surfaces(s["instance_left"], s["material_left"], PHOTO_SURFACE_RADIUS + sensor)
    judged = core & inside & (s["class_left"] == 0) & _textured(left)
    n = int(judged.sum())
    if n < PHOTO_MIN_PIXELS:
        if unjudged is not None:
            unjudged.append(f"{n} textured matte pixels inside surfaces (fewer than {PHOTO_MIN_PIXELS})")
        return None
    test = photometric_test(left, right, s["disp_left"], judged)
    gain, se = test[0]
    if gain > PHOTO_SIGMAS * se:
        err, off = photometric_error(left, right, s["disp_left"], judged)
        return (
            f"photometric: median |left - warped right| = {err:.4f} on {n} textured matte pixels, but {off:.4f} with the "
            f"disparity shifted by 1-2 px ({gain / se:.1f} standard errors; the ground truth should align best)"
        )
    blind = [c for c in (-1, 1) if test[c][0] <= PHOTO_SIGMAS * test[c][1]]
    if blind and unjudged is not None:
        unjudged.append(f"a right view moved by {blind[0]:+d} px would go unseen on its {n} textured matte pixels")
    return None


def provenance_problems(folder: Path, meta: dict, manifest: dict) -> list[str]:
    """Whether the sample in `folder` is the dataset's sample of that index: the index, dataset seed, preset and
    config hash its meta.json records against the folder's name and the manifest's config (a field a sample of
    an older version lacks is not compared)."""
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
    if not out and "config_sha256" in meta and config and meta["config_sha256"] != _config_hash(config):
        out.append(
            f"meta.json: made with config {meta['config_sha256']}, the manifest's is {_config_hash(config)} (another "
            "dataset's sample, made with other options)"
        )
    return out


_HASHES: dict[str, str] = {}


def _config_hash(config: dict) -> str:
    """dataset.config.config_hash, once per distinct config (a check compares it for every sample)."""
    import json

    from clearstereo.dataset.config import config_hash

    key = json.dumps(config, sort_keys=True)
    if key not in _HASHES:
        try:
            _HASHES[key] = config_hash(config)
        except (ValueError, TypeError, KeyError, AttributeError):
            _HASHES[key] = ""  # a config this version cannot read: compared as never equal
    return _HASHES[key]


@dataclass
class Survey:
    """One pass over a dataset's samples (or a shard of them): the bad ones with their problems, how many were
    looked at, which renderer made how many, and what the layouts could not place."""

    bad: dict[str, list[str]] = field(default_factory=dict)
    checked: int = 0
    renderers: collections.Counter = field(default_factory=collections.Counter)
    placements: dict[str, dict] = field(default_factory=dict)
    unjudged: dict[str, str] = field(default_factory=dict)  # samples the photometric test could not judge, and why
    complete: set[int] = field(default_factory=set)  # the samples whole and this dataset's (consistent or not)
    results: dict[str, tuple] = field(default_factory=dict)  # each sample's findings (_survey_one), by name


def _survey_one(folder: Path, manifest: dict | None, worlds: dict) -> tuple[str, list[str], bool, str | None, dict, list[str]]:
    """(name, problems, complete and this dataset's, renderer key, room placement records, why the photometric
    test could not judge it) of one sample."""
    problems, s = _read_checked(folder)
    if not problems and manifest is not None:
        problems = provenance_problems(folder, s["meta"], manifest)
    complete = not problems
    if s is None:  # unreadable: what the renderer and layout records say is still counted where they parse
        meta, scene = _json_or_empty(folder / "meta.json"), _json_or_empty(folder / "scene.json")
    else:
        meta, scene = s["meta"], s["scene"]
    unjudged: list[str] = []
    problems = problems or consistency_problems(s, unjudged) + _world_problems(s, worlds)
    return folder.name, problems, complete, _renderer_key(meta), room_records(scene), unjudged


def _json_or_empty(path: Path) -> dict:
    try:
        obj = read_json(path)
    except ValueError:
        return {}
    return obj if isinstance(obj, dict) else {}


def survey(
    root: Path, workers: int = 1, shard: tuple[int, int] = (0, 1), progress: bool = False, known: Survey | None = None, again=()
) -> Survey:
    """Check every sample of the dataset (of this shard: indices I, I+N, ...) in `workers` processes; with all
    samples, also the manifest against the disk ('manifest.json' among the bad). `known`: an earlier survey of
    the same dataset whose findings stand for every sample but those named in `again` (a repair's)."""
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    root = Path(root)
    out = Survey()
    if not (root / "manifest.json").is_file():
        out.bad["manifest.json"] = ["missing"]
        manifest = None
    else:
        try:
            manifest = read_json(root / "manifest.json")
        except ValueError as e:
            out.bad["manifest.json"] = [str(e)]
            manifest = None
    folders = [f for f in sample_format.sample_folders(root) if int(f.name) % shard[1] == shard[0]]
    again = set(again)
    reuse = {} if known is None else {k: v for k, v in known.results.items() if k not in again}
    jobs = [f for f in folders if f.name not in reuse]
    one = functools.partial(_survey_one, manifest=manifest, worlds=_worlds(manifest))  # sent once a chunk, not a sample
    complete = 0
    pool = ProcessPoolExecutor(workers) if workers > 1 and len(jobs) > 1 else None
    try:
        results = pool.map(one, jobs, chunksize=max(1, min(64, len(jobs) // (8 * workers)))) if pool else map(one, jobs)
        results = tqdm(results, total=len(jobs), desc=f"check {root.name}", unit="sample", disable=not progress)
        fresh = {r[0]: r for r in results}
        for f in folders:
            out.results[f.name] = fresh[f.name] if f.name in fresh else reuse[f.name]
            name, problems, ok, renderer, rooms, unjudged = out.results[f.name]
            complete += ok
            if ok:
                out.complete.add(int(name))
            if problems:
                out.bad[name] = problems
            if renderer is not None:
                out.renderers[renderer] += 1
            add_placements(out.placements, rooms)
            if unjudged and not problems:
                out.unjudged[name] = unjudged[0]
    finally:
        if pool is not None:
            pool.shutdown()
    out.checked = len(folders)
    if manifest is not None:
        found = {int(f.name) for f in folders}
        mine = range(shard[0], int(manifest.get("num_scenes", 0)), shard[1])
        missing = sorted(set(mine) - found)
        problems = []
        if missing:
            of = f"{len(mine)} of shard {shard[0]}/{shard[1]}" if shard[1] > 1 else manifest["num_scenes"]
            problems.append(f"{len(missing)} of {of} samples missing (first: {missing[0]:06d})")
        if shard[1] == 1 and "samples_present" in manifest and manifest["samples_present"] != complete:
            problems.append(
                f"records {manifest['samples_present']} samples present, {complete} complete ones are on disk (--repair recounts)"
            )
        if problems:
            out.bad["manifest.json"] = problems
    return out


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


def _renderer_key(meta: dict) -> str | None:
    """The backend and the options it pins (Mitsuba's variant, Cycles' device) a sample's meta.json records."""
    r = meta.get("renderer") if isinstance(meta, dict) else None
    if not isinstance(r, dict):
        return None
    return " ".join(str(r.get(k)) for k in ("backend", *pinned_options(r.get("backend"))) if r.get(k) is not None)


def room_records(scene: dict) -> dict:
    info = scene.get("info") if isinstance(scene, dict) else None
    rooms = info.get("room") if isinstance(info, dict) else None
    return rooms if isinstance(rooms, dict) else {}


def add_placements(out: dict[str, dict], rooms: dict) -> None:
    for feature, rec in rooms.items():
        if isinstance(rec, dict) and "placed" in rec:
            entry = out.setdefault(feature, {"asked": 0, "placed": 0, "not placed": {}})
            entry["asked"] += 1
            if rec["placed"]:
                entry["placed"] += 1
            else:
                entry["not placed"][rec["why"]] = entry["not placed"].get(rec["why"], 0) + 1


def placements(root: Path) -> dict[str, dict]:
    """What the layouts were asked to place and could not: {feature: {"asked", "placed", "not placed": {why: n}}}
    from each scene.json's `info.room` records (a glass door asked with probability 1 that did not fit says why)."""
    out: dict[str, dict] = {}
    for folder in sample_format.sample_folders(root):
        add_placements(out, room_records(_json_or_empty(folder / "scene.json")))
    return out
