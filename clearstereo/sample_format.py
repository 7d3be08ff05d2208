"""The files of one dataset sample, defined once: the writer, `check`, `preview` and the training reader all
read this table (names, formats, dtypes, what "nothing" is), so the format cannot drift between them.

<dataset>/manifest.json and <dataset>/scenes/<index:06d>/ holding FILES (plus left.exr/right.exr with --exr).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from clearstereo import fileio

NO_CLASS = 255  # class_left where no surface is hit
VISIBLE = 255  # occ_left where the point is seen by the right camera (0 = occluded)


@dataclass(frozen=True)
class SampleFile:
    key: str  # the array's name in a loaded sample
    name: str  # file name in the sample folder
    format: str  # png | pfm | exr | json
    dtype: str | None  # numpy dtype of the array (None for JSON)
    channels: int  # 3 = (H, W, 3), 1 = (H, W)
    meaning: str
    ground_truth: bool = False
    optional: str | None = None  # the name `render --labels` knows it by, where it may be left out


FILES: tuple[SampleFile, ...] = (
    SampleFile("left", "left.png", "png", "uint8", 3, "sRGB 8-bit left image"),
    SampleFile("right", "right.png", "png", "uint8", 3, "sRGB 8-bit right image"),
    SampleFile(
        "disp_left", "disp_left.pfm", "pfm", "float32", 1, "first-surface disparity (glass included), fx*B/Z, 0 = nothing hit", True
    ),
    SampleFile("disp_right", "disp_right.pfm", "pfm", "float32", 1, "first-surface disparity of the right view", True, "disp_right"),
    SampleFile("disp_left_behind", "disp_left_behind.pfm", "pfm", "float32", 1, "first non-transparent surface along the same ray", True),
    SampleFile(
        "depth_left", "depth_left.exr", "exr", "float32", 1, "planar Z of the first surface (channel 'Z'), 0 = nothing hit", True, "depth"
    ),
    SampleFile("occ_left", "occ_left.png", "png", "uint8", 1, "255 = seen by the right camera, 0 = occluded", True),
    SampleFile("class_left", "class_left.png", "png", "uint8", 1, "Booster class 0-3 of the first surface, 255 = nothing", True),
    SampleFile("instance_left", "instance_left.png", "png", "uint16", 1, "object index + 1, 0 = nothing", True),
    SampleFile("material_left", "material_left.png", "png", "uint16", 1, "material id + 1 (meta.json 'materials'), 0 = nothing", True),
    SampleFile(
        "disp_left_layers",
        "disp_left_layers.exr",
        "layers",
        "float32",
        1,
        "every surface along the left ray up to the first opaque one: channels layerNN.disp/.class/.instance",
        True,
        "layers",
    ),
    SampleFile("calib", "calib.json", "json", None, 0, "fx, fy, cx, cy, baseline, width, height"),
    SampleFile("scene", "scene.json", "json", None, 0, "the full scene description: re-rendering it reproduces the sample"),
    SampleFile("meta", "meta.json", "json", None, 0, "seeds, versions, backend settings, timings"),
)
# With several illuminations (render --illuminations K): left.png/right.png are illumination 0 (the lights of
# scene.json); illumination k >= 1 is ILLUMINATIONS/<k>/left.png, right.png, its lights in ILLUMINATIONS_JSON.
ILLUMINATIONS = "illuminations"
ILLUMINATIONS_JSON = "illuminations.json"


def illumination_dir(folder: Path, k: int) -> Path:
    """The folder holding illumination k's left.png and right.png (k = 0: the sample folder itself)."""
    return Path(folder) if k == 0 else Path(folder) / ILLUMINATIONS / str(k)


def illumination_count(meta: dict) -> int:
    return int(meta.get("illuminations", 1))


# How a sample's files are stored (render --storage): "standard" as above (PFM disparities, ZIP EXRs: what other
# toolkits read); "compact", the same values in fewer bytes: disparities as float32 EXRs (channel "disparity",
# disp_*.exr), every EXR Zstandard-compressed (OpenEXR >= 3.4) with the layers' classes and instances as integer
# channels, PNGs optimised. Both decode to the same bits. A sample's meta.json records its storage and labels.
STORAGES = ("standard", "compact")
DISPARITY_CHANNEL = "disparity"
OPTIONAL_LABELS = tuple(f.optional for f in FILES if f.optional)  # what --labels may leave out


def file_name(key: str, storage: str = "standard") -> str:
    f = BY_KEY[key]
    return f.name.replace(".pfm", ".exr") if storage == "compact" and f.format == "pfm" else f.name


def stored(meta: dict) -> tuple[str, tuple[str, ...]]:
    """(storage, optional labels kept) of a sample, as its meta.json records them (older samples: standard, all)."""
    labels = meta.get("labels", OPTIONAL_LABELS) if isinstance(meta, dict) else OPTIONAL_LABELS
    return (meta.get("storage", "standard") if isinstance(meta, dict) else "standard"), tuple(labels)


def keys_of(meta: dict) -> list[str]:
    """The keys of the files a sample holds, from its meta.json."""
    _, labels = stored(meta)
    return [f.key for f in FILES if f.optional is None or f.optional in labels]


def names_of(meta: dict) -> list[str]:
    """The names of the files a sample holds, from its meta.json."""
    storage, _ = stored(meta)
    return [file_name(k, storage) for k in keys_of(meta)]


BY_KEY = {f.key: f for f in FILES}
GT_FILES = tuple(f.name for f in FILES if f.ground_truth)
SAMPLE_FILES = tuple(f.name for f in FILES)
EXR_CHANNEL = "Z"


def sample_dir(root: Path, index: int) -> Path:
    return Path(root) / "scenes" / f"{index:06d}"


def sample_folders(root: Path) -> list[Path]:
    scenes = Path(root) / "scenes"
    return sorted(scenes.glob("[0-9]" * 6)) if scenes.is_dir() else []


def read(folder: Path, key: str):
    """One array (or JSON object) of a sample, as the table says, in either storage; ValueError naming the file
    if unreadable."""
    f = BY_KEY[key]
    path = Path(folder) / f.name
    if f.format == "json":
        return fileio.read_json(path)
    if f.format == "pfm":
        compact = Path(folder) / file_name(key, "compact")
        if not path.is_file() and compact.is_file():
            channels = fileio.read_exr(compact)
            if DISPARITY_CHANNEL not in channels:
                raise ValueError(f"{compact}: no channel {DISPARITY_CHANNEL!r} (has {', '.join(channels)})")
            return channels[DISPARITY_CHANNEL]
        return fileio.read_pfm(path)
    if f.format == "layers":
        return read_layers(path, lambda: (read(folder, "disp_left"), read(folder, "class_left"), read(folder, "instance_left")))
    if f.format == "exr":
        channels = fileio.read_exr(path)
        if EXR_CHANNEL not in channels:
            raise ValueError(f"{path}: no channel {EXR_CHANNEL!r} (has {', '.join(channels)})")
        return channels[EXR_CHANNEL]
    return fileio.read_png(path)


def load(folder: Path, keys=None) -> dict:
    """The sample's arrays by key (all of FILES by default)."""
    return {k: read(folder, k) for k in (keys or BY_KEY)}


def write(folder: Path, key: str, value, storage: str = "standard") -> None:
    """Write one entry atomically in its format and storage, checking its dtype and shape against the table."""
    f = BY_KEY[key]
    path = Path(folder) / file_name(key, storage)
    compact = storage == "compact"
    if f.format == "json":
        fileio.write_json(path, value)
        return
    if f.format == "layers":
        write_layers(path, *value, compact=compact)
        return
    a = np.asarray(value)
    if a.dtype != np.dtype(f.dtype) or a.ndim != (3 if f.channels == 3 else 2):
        raise ValueError(f"{f.name}: expected {f.dtype} with {f.channels} channel(s), got {a.dtype} {a.shape}")
    if f.format == "pfm" and compact:
        fileio.write_exr(path, {DISPARITY_CHANNEL: a}, compression="zstd")
    elif f.format == "pfm":
        fileio.write_pfm(path, a)
    elif f.format == "exr":
        fileio.write_exr(path, {EXR_CHANNEL: a}, compression="zstd" if compact else "zip")
    else:
        fileio.write_png(path, a, optimize=compact)


LAYER_FIELDS = ("disp", "class", "instance")


FIRST_LAYER = "clearstereoFirstLayer"  # a compact layers file's header: its first layer (1: layer 0 is not in it)


def write_layers(path: Path, disp: np.ndarray, cls: np.ndarray, instance: np.ndarray, compact: bool = False) -> None:
    """One EXR: for each layer k, channels layerKK.disp, layerKK.class, layerKK.instance; float32 (small integers
    are exact in float32). Compact: Zstandard, the classes and instances as unsigned integer channels, and layer
    0 left out where there are more (it is disp_left, class_left and instance_left, bit for bit)."""
    first = 1 if compact and len(disp) > 1 else 0
    channels = {}
    for k in range(first, len(disp)):
        channels[f"layer{k:02d}.disp"] = disp[k].astype(np.float32)
        for name, a in zip(LAYER_FIELDS[1:], (cls[k], instance[k])):
            channels[f"layer{k:02d}.{name}"] = a.astype(np.uint32 if compact else np.float32)
    fileio.write_exr(path, channels, compression="zstd" if compact else "zip", attributes={FIRST_LAYER: first} if compact else None)


def read_layers(path: Path, first_surface=None) -> dict:
    """{'disp': (L, H, W) float32, 'class': uint8, 'instance': uint16} from a layers EXR; a compact one without
    layer 0 takes it from `first_surface()` (the sample's disp_left, class_left, instance_left)."""
    ch, header = fileio.read_exr_header(path)
    first = int(header.get(FIRST_LAYER, 0))
    n = first + len({c.split(".")[0] for c in ch if c.startswith("layer")})
    names = [f"layer{k:02d}.{f}" for k in range(first, n) for f in LAYER_FIELDS]
    missing = [c for c in names if c not in ch]
    if missing or n == 0 or (first and first_surface is None):
        raise ValueError(f"{path}: not a layers file (missing channel {missing[0] if missing else 'layer00.disp'})")
    if first:
        for name, a in zip(LAYER_FIELDS, first_surface()):
            ch[f"layer00.{name}"] = a
    stack = lambda f, dt: np.stack([ch[f"layer{k:02d}.{f}"] for k in range(n)]).astype(dt)  # noqa: E731
    return {"disp": stack("disp", np.float32), "class": stack("class", np.uint8), "instance": stack("instance", np.uint16)}


def problems_of_arrays(s: dict) -> list[str]:
    """Shapes and dtypes of loaded arrays against calib.json and the table (empty = good)."""
    c = s["calib"]
    try:
        h, w = int(c["height"]), int(c["width"])
        [float(c[k]) for k in ("fx", "fy", "cx", "cy", "baseline")]
    except (KeyError, TypeError, ValueError):
        return ["calib.json: expected width, height, fx, fy, cx, cy, baseline"]
    problems = []
    for k, a in s.items():
        f = BY_KEY.get(k)
        if f is None or f.format == "json":
            continue
        if f.format == "layers":
            if a["disp"].shape[1:] != (h, w):
                problems.append(f"{k}: layers of {a['disp'].shape[1:]}, expected {(h, w)}")
            continue
        shape = (h, w, 3) if f.channels == 3 else (h, w)
        if a.shape != shape:
            problems.append(f"{k}: shape {a.shape}, expected {shape}")
        elif a.dtype != np.dtype(f.dtype):
            problems.append(f"{k}: dtype {a.dtype}, expected {f.dtype}")
    return problems


# manifest.json's record of the samples its counts hold (bit i = sample i counted, whole when it was counted):
# written by the dataset's runs, read by them and by the training reader as the dataset's index.
COUNTED = "samples_counted"


def decode_counted(manifest: dict) -> np.ndarray | None:
    """The bitmap of counted samples (bool per index), or None for a manifest written before it was kept."""
    import base64
    import zlib

    rec = manifest.get(COUNTED)
    if not isinstance(rec, dict) or "bits" not in rec:
        return None
    bits = np.unpackbits(np.frombuffer(zlib.decompress(base64.b64decode(rec["bits"])), np.uint8))
    return bits[: int(rec["n"])].astype(bool)


def encode_counted(manifest: dict, counted: np.ndarray) -> None:
    import base64
    import zlib

    packed = zlib.compress(np.packbits(counted.astype(np.uint8)).tobytes(), 9)
    manifest[COUNTED] = {"n": int(counted.size), "bits": base64.b64encode(packed).decode("ascii")}


def counted_indices(manifest: dict | None) -> set[int]:
    """The indices a manifest counts as complete samples of its dataset (empty for one that keeps no record)."""
    counted = decode_counted(manifest) if isinstance(manifest, dict) else None
    return set() if counted is None else set(np.flatnonzero(counted).tolist())


def present_indices(root: Path) -> set[int]:
    """The sample folders of a dataset, by index, from one listing of scenes/ (no file is opened)."""
    import os

    scenes = Path(root) / "scenes"
    if not scenes.is_dir():
        return set()
    return {int(e.name) for e in os.scandir(scenes) if len(e.name) == 6 and e.name.isdigit() and e.is_dir()}


def counted_samples(root: Path) -> tuple[list[int], int] | None:
    """(the counted samples whose folders are there, by index; illuminations a sample) from manifest.json's
    record and one listing of scenes/; None where the manifest keeps no record (or cannot be read)."""
    try:
        manifest = fileio.read_json(Path(root) / "manifest.json")
    except ValueError:
        return None
    if not isinstance(manifest, dict) or decode_counted(manifest) is None:
        return None
    illuminations = int((manifest.get("config") or {}).get("illuminations") or 1)
    return sorted(counted_indices(manifest) & present_indices(root)), illuminations
