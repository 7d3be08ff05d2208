"""File formats, shared by the renderer side and training: PFM, float32 multichannel EXR (one or more named
channels: depth 'Z', linear 'R', 'G', 'B'), 8/16-bit PNG, JSON, Radiance RGBE (.hdr) environment maps.

Writers go through a temporary name and `os.replace`, so a killed process never leaves a half-written file.
Readers raise ValueError naming the file. And the files of a user's folder (meshes, assets, textures,
environments), listed in a fixed order.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from clearstereo.errors import UserError


def _writable_parent(path: Path, what: str, itself: bool = False) -> None:
    parent = next((q for q in ([path] if itself else []) + list(path.parents) if q.exists()), None)
    if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise UserError(f"{what} {str(path)!r}: cannot write there ({parent} is not a writable folder)")


def check_writable_file(path, what: str) -> None:
    """`path` can be written as a file (not a folder, its nearest existing parent a writable folder); creates nothing."""
    path = Path(path)
    if path.is_dir():
        raise UserError(f"{what} {str(path)!r}: is a folder; expected a file name")
    _writable_parent(path, what)


def check_writable_dir(path, what: str) -> None:
    """`path` is, or can be made, a writable folder; creates nothing."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"{what} {str(path)!r}: exists and is not a folder")
    _writable_parent(path, what, itself=True)


def atomic_write(path, write) -> Path:
    """`write(tmp)` to a temporary name beside `path` (this process's own), then renamed over `path`: readers
    see the old file or the whole new one, never a part; the temporary is removed if `write` fails. Missing
    parent folders are created (a results file may name a folder that does not exist yet)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_pfm(path, data: np.ndarray) -> None:
    """Little-endian PFM, rows stored bottom to top as the format requires."""
    a = np.asarray(data, dtype=np.float32)
    if a.ndim == 2:
        header = b"Pf\n"
    elif a.ndim == 3 and a.shape[2] == 3:
        header = b"PF\n"
    else:
        raise ValueError(f"write_pfm: expected (H, W) or (H, W, 3), got {a.shape}")
    body = np.ascontiguousarray(np.flipud(a)).astype("<f4").tobytes()

    def write(tmp):
        with open(tmp, "wb") as f:
            f.write(header + f"{a.shape[1]} {a.shape[0]}\n".encode() + b"-1.0\n" + body)

    atomic_write(path, write)


def read_pfm(path) -> np.ndarray:
    with open(path, "rb") as f:
        kind = f.readline().strip()
        if kind not in (b"PF", b"Pf"):
            raise ValueError(f"{path}: not a PFM file (header {kind[:8]!r})")
        dims = f.readline().split()
        while not dims:  # some writers put comments/blank lines
            dims = f.readline().split()
        try:
            w, h = int(dims[0]), int(dims[1])
            scale = float(f.readline().strip())
        except (ValueError, IndexError):
            raise ValueError(f"{path}: malformed PFM header") from None
        channels = 3 if kind == b"PF" else 1
        count = w * h * channels
        raw = f.read(count * 4)
        data = np.frombuffer(raw[: len(raw) // 4 * 4], dtype="<f4" if scale < 0 else ">f4")
    if data.size != count:
        raise ValueError(f"{path}: truncated PFM (expected {count} values, got {data.size})")
    data = data.reshape((h, w, 3) if channels == 3 else (h, w))
    return np.flipud(data).astype(np.float32)


EXR_COMPRESSIONS = {"zip": "ZIP_COMPRESSION", "zstd": "ZSTD_COMPRESSION"}  # both lossless


def exr_compression(name: str):
    """OpenEXR's constant for a lossless compression; a clear error where this OpenEXR lacks it (Zstandard: 3.4)."""
    import OpenEXR

    value = getattr(OpenEXR, EXR_COMPRESSIONS[name], None)
    if value is None:
        raise ValueError(f"EXR compression {name!r} needs OpenEXR >= 3.4 (this is {OpenEXR.__version__}): pip install -U openexr")
    return value


def write_exr(path, channels: dict[str, np.ndarray], compression: str = "zip", attributes: dict | None = None) -> None:
    """Scanline EXR, losslessly compressed (ZIP, or Zstandard), one entry per channel name (e.g. {'Z': depth}):
    float32, or uint32 for an unsigned integer array; `attributes`: extra header entries (ints, strings)."""
    import OpenEXR

    data = {k: np.ascontiguousarray(v, dtype=np.uint32 if np.asarray(v).dtype == np.uint32 else np.float32) for k, v in channels.items()}
    method = exr_compression(compression)

    def write(tmp):
        header = {"compression": method, "type": OpenEXR.scanlineimage, **(attributes or {})}
        with OpenEXR.File(header, data) as f:
            f.write(str(tmp))

    atomic_write(path, write)


def read_exr(path) -> dict[str, np.ndarray]:
    return read_exr_header(path)[0]


def read_exr_header(path) -> tuple[dict[str, np.ndarray], dict]:
    """(channels, header) of an EXR."""
    import OpenEXR

    try:
        with OpenEXR.File(str(path)) as f:
            return {k: np.array(v.pixels) for k, v in f.channels().items()}, dict(f.header())
    except Exception as e:
        raise ValueError(f"{path}: cannot read EXR: {e}") from None


def write_png(path, image: np.ndarray, optimize: bool = False) -> None:
    """uint8 (H, W) or (H, W, 3), or uint16 (H, W); `optimize`: Pillow's search for the smallest encoding
    (lossless, slower)."""
    from PIL import Image

    a = np.asarray(image)
    if a.dtype == np.uint16 and a.ndim == 2:
        img = Image.fromarray(np.ascontiguousarray(a))  # Pillow picks mode I;16 (16-bit greyscale PNG)
    elif a.dtype == np.uint8:
        img = Image.fromarray(np.ascontiguousarray(a))
    else:
        raise ValueError(f"write_png: expected uint8 or uint16, got {a.dtype}")
    atomic_write(path, lambda tmp: img.save(tmp, format="PNG", **({"optimize": True} if optimize else {})))


def read_png(path) -> np.ndarray:
    from PIL import Image

    try:
        with Image.open(path) as img:
            if img.mode in ("I;16", "I;16B", "I"):
                return np.asarray(img, dtype=np.uint16) if img.mode != "I" else np.asarray(img).astype(np.uint16)
            return np.asarray(img)
    except OSError as e:
        raise ValueError(f"{path}: cannot read PNG: {e}") from None


def read_rgb(path) -> np.ndarray:
    """Any image Pillow reads, as (H, W, 3) uint8 RGB; 16-bit greyscale is scaled to 8 bits."""
    from PIL import Image

    try:
        with Image.open(path) as img:
            img.load()
            if img.mode in ("I;16", "I;16B", "I"):
                a = (np.asarray(img, dtype=np.float64) / 257.0).round().astype(np.uint8)
                return np.repeat(a[..., None], 3, axis=2)
            return np.asarray(img.convert("RGB"))
    except (OSError, SyntaxError, ValueError) as e:
        raise ValueError(f"{path}: cannot read image ({e})") from None


def file_sha256(path) -> str:
    """The 16 hex digits of a file's SHA-256 that scene.json records for its worlds and assets."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def atomic_write_text(path, text: str) -> None:
    atomic_write(path, lambda tmp: Path(tmp).write_text(text))


def write_json(path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=1) + "\n")


MAGIC = (  # the first bytes of the files users hand to the wrong flag
    (b"\x89PNG", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"Pf\n", "a PFM disparity map"),
    (b"PF\n", "a PFM image"),
    (b"\x76\x2f\x31\x01", "an OpenEXR image"),
    (b"PK\x03\x04", "a zip archive (PyTorch checkpoints are one)"),
    (b"\x80", "a Python pickle (an old-style PyTorch checkpoint)"),
    (b"{", "a JSON file"),
)


def describe_file(path) -> str:
    """What a file is, from its first bytes: 'a PNG image', 'a JSON file', ... or 'a text file' / 'a binary file'."""
    with open(path, "rb") as f:
        head = f.read(64)
    for magic, what in MAGIC:
        if head.startswith(magic):
            return what
    if not head:
        return "an empty file"
    try:
        head.decode("utf-8")
        return "a text file"
    except UnicodeDecodeError:
        return "a binary file"


def read_json(path):
    try:
        return json.loads(Path(path).read_text())
    except UnicodeDecodeError:
        raise ValueError(f"{path}: {describe_file(path)}, not a JSON file") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: {describe_file(path)}, not valid JSON ({e})") from None
    except OSError as e:
        raise ValueError(f"{path}: cannot read JSON: {e.strerror or e}") from None


def read_hdr(path) -> np.ndarray:
    """(H, W, 3) float32 linear RGB of an OpenEXR or Radiance RGBE file; ValueError naming the file."""
    p = Path(path)
    if p.suffix.lower() == ".exr":
        ch = read_exr(p)
        if "RGB" in ch and ch["RGB"].ndim == 3:
            return ch["RGB"][..., :3].astype(np.float32)
        if not all(c in ch for c in "RGB"):
            raise ValueError(f"{p}: an environment map needs R, G, B channels (has {', '.join(ch)})")
        return np.stack([ch[c] for c in "RGB"], -1).astype(np.float32)
    if p.suffix.lower() == ".hdr":
        return _read_rgbe(p)
    raise ValueError(f"{p}: expected an .exr or .hdr environment map")


def hdr_header_ok(path) -> bool:
    """A cheap check that `path` starts like an OpenEXR or Radiance file."""
    with open(path, "rb") as f:
        head = f.read(10)
    return head[:4] == b"\x76\x2f\x31\x01" or head.startswith((b"#?RADIANCE", b"#?RGBE"))


def _read_rgbe(p: Path) -> np.ndarray:
    data = p.read_bytes()
    if not data.startswith((b"#?RADIANCE", b"#?RGBE")):
        raise ValueError(f"{p}: not a Radiance .hdr file")
    end = data.find(b"\n\n")
    if end < 0 or b"FORMAT=32-bit_rle_rgbe" not in data[:end]:
        raise ValueError(f"{p}: unsupported .hdr header (expected FORMAT=32-bit_rle_rgbe)")
    line_end = data.find(b"\n", end + 2)
    size = data[end + 2 : line_end].split()
    if len(size) != 4 or size[0] != b"-Y" or size[2] != b"+X":
        raise ValueError(f"{p}: unsupported .hdr orientation {b' '.join(size)!r} (expected -Y H +X W)")
    h, w = int(size[1]), int(size[3])
    buf, pos = np.frombuffer(data, np.uint8), line_end + 1
    rgbe = np.empty((h, w, 4), np.uint8)
    try:
        for y in range(h):
            if 8 <= w < 32768 and buf[pos] == 2 and buf[pos + 1] == 2 and (int(buf[pos + 2]) << 8 | buf[pos + 3]) == w:
                pos += 4
                for c in range(4):  # run-length encoded, one channel after the other
                    x = 0
                    while x < w:
                        n = int(buf[pos])
                        if n > 128:
                            rgbe[y, x : x + n - 128, c] = buf[pos + 1]
                            x, pos = x + n - 128, pos + 2
                        else:
                            rgbe[y, x : x + n, c] = buf[pos + 1 : pos + 1 + n]
                            x, pos = x + n, pos + 1 + n
            else:  # flat scanline
                rgbe[y] = buf[pos : pos + 4 * w].reshape(w, 4)
                pos += 4 * w
    except (IndexError, ValueError):
        raise ValueError(f"{p}: truncated .hdr data") from None
    e = rgbe[..., 3].astype(np.int32)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)
    return ((rgbe[..., :3].astype(np.float64) + 0.5) * scale[..., None] * (e[..., None] > 0)).astype(np.float32)


def write_rgbe(path, rgb: np.ndarray) -> None:
    """A flat (uncompressed) Radiance file: for tests and for users converting maps."""
    rgb = np.asarray(rgb, np.float64)
    m = rgb.max(axis=2)
    e = np.where(m > 1e-32, np.floor(np.log2(np.maximum(m, 1e-32))) + 1, 0)
    mant = np.where(m[..., None] > 1e-32, rgb / np.ldexp(1.0, e.astype(int))[..., None] * 256.0, 0)
    out = np.concatenate([np.clip(mant, 0, 255), np.where(m > 1e-32, e + 128, 0)[..., None]], 2).astype(np.uint8)
    header = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {rgb.shape[0]} +X {rgb.shape[1]}\n".encode()
    Path(path).write_bytes(header + out.tobytes())


def user_folder_files(folder: str, suffixes: tuple[str, ...], where: str) -> list[Path]:
    """The files of a user folder with these suffixes, sorted (the pick is seeded, so the order must be fixed)."""
    from clearstereo.schema import SchemaError

    d = Path(folder)
    if not d.is_dir():
        raise SchemaError(f"{where}: {folder!r} is not a folder")
    files = sorted(p for p in d.rglob("*") if p.suffix.lower() in suffixes and p.is_file())
    if not files:
        raise SchemaError(f"{where}: no {'/'.join(suffixes)} files in {folder!r}")
    return files
