"""Procedural textures as linear-RGB float32 arrays; both backends receive the same pixels."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np

from clearstereo.colour import srgb_to_linear
from clearstereo.materials.noise import fbm, fibres, periodic_value_noise
from clearstereo.materials.prints import print_image
from clearstereo.materials.spec import PRINT_KINDS, Texture
from clearstereo.provenance import usable_cpus


def _wood(rng, u, v, res, n):
    """Boards along u (n per tile, each with its own figure and shade): flat-sawn growth rings as broad
    wavering bands along the board (light early wood grading into darker late wood), colour streaks and fine
    fibres along the grain, pores, and dark joints between boards and where boards butt end to end."""
    # boards run along u, so what depends on the board alone is one value per row (v is constant along rows),
    # broadcast against the columns: the same numbers as over the whole image, at a fraction of the work
    u, v = u[:1], v[:, :1]
    y = v * n
    board = np.floor(y).astype(int) % n
    local = y - np.floor(y)
    # The image-sized steps run in place (a table's wood is up to 4096 pixels square), each the operation
    # the plain expression in its comment does, in its order: the same bits at a fraction of the memory.
    # the rings: a board's across-position bent by slow noise stretched along the grain, and a cathedral arch
    bend = fibres(rng, res, 2, 2 * n)  # bend = fibres * 0.7 + fibres * 0.3
    bend *= 0.7
    bend += fibres(rng, res, 5, 6 * n) * 0.3
    arch = u * rng.integers(1, 3, n)[board]  # arch = |sin(pi (u k + phase))|
    arch += rng.uniform(0, 1, n)[board]
    arch *= np.pi
    np.abs(np.sin(arch, out=arch), out=arch)
    rings = (local - 0.5) ** 2 * rng.uniform(8, 20, n)[board]  # rings = this + 1.2 bend + 0.8 arch + offset
    f = 1.2 * bend
    f += rings
    arch *= 0.8
    f += arch
    f += rng.uniform(0, 10, n)[board]
    f *= rng.uniform(1.5, 3.0, n)[board]
    f -= np.floor(f)  # the ring's phase
    late = f  # late = clip((f - 0.45) / 0.45, 0, 1) ** 1.5: early wood light, grading into dark late wood
    late -= 0.45
    late /= 0.45
    np.power(np.clip(late, 0, 1, out=late), 1.5, out=late)
    streaks = fibres(rng, res, 4, res // 16)  # colour streaks along the grain
    grain = fibres(rng, res, 16, res // 2)  # grain = fibres * 0.6 + fibres * 0.4
    grain *= 0.6
    grain += fibres(rng, res, 48, res // 4) * 0.4
    pores = fibres(rng, res, 96, res // 2)  # pores = clip((fibres - 0.75) / 0.1, 0, 1)
    pores -= 0.75
    pores /= 0.1
    np.clip(pores, 0, 1, out=pores)
    # w = 0.85 - 0.5 late + 0.25 (streaks - 0.5) + 0.35 (grain - 0.5) - 0.15 pores, then a board's shade
    w = late
    w *= 0.5
    np.subtract(0.85, w, out=w)
    streaks -= 0.5
    streaks *= 0.25
    w += streaks
    grain -= 0.5
    grain *= 0.35
    w += grain
    pores *= 0.15
    w -= pores
    w *= rng.uniform(0.85, 1.05, n)[board]
    joint = np.minimum(local, 1 - local) < 0.004 * n  # about 1.5 mm at 0.4 m tiles
    ends = rng.uniform(0, 1, n)[board]  # one butt joint per board per tile, at its own place
    butt = (np.abs(((u - ends + 0.5) % 1.0) - 0.5) < 0.0015) & (n > 2)
    w[joint | butt] = 0.1  # dark joints
    return np.clip(w, 0, 1, out=w)


def _marble(rng, u, v, res, n):
    """Marble: long wispy veins across the slab (a sine of a gently turbulent phase, the width varying along
    them), fainter fine veins, soft clouds and fine crystals."""
    turb = fbm(rng, res, 2, octaves=8, gain=0.6)
    turb2 = fbm(rng, res, 4, octaves=7, gain=0.6)
    width = 0.02 + 0.06 * fbm(rng, res, 3, octaves=3)
    main = np.abs(np.sin(np.pi * (n * (u + 0.3 * v) + 1.8 * turb)))
    fine = np.abs(np.sin(np.pi * (3 * n * (0.5 * u - v) + 3.0 * turb2)))
    veins = np.exp(-main / width) + 0.35 * np.exp(-fine / 0.02)
    clouds = fbm(rng, res, 3, octaves=5)
    crystals = periodic_value_noise(rng, res, res // 4)
    return np.clip(0.95 - 0.8 * veins - 0.25 * (clouds - 0.5) + 0.05 * (crystals - 0.5), 0, 1)


def _granite(rng, u, v, res, n):
    """Granite and similar stone: a mottled ground with dark and light grains of several sizes."""
    ground = fbm(rng, res, max(4, n), octaves=5)
    grains = periodic_value_noise(rng, res, res // 6) * 0.6 + periodic_value_noise(rng, res, res // 3) * 0.4
    dark = np.clip((grains - 0.62) / 0.1, 0, 1)
    light = np.clip((0.3 - grains) / 0.1, 0, 1)
    return np.clip(0.6 + 0.35 * (ground - 0.5) - 0.5 * dark + 0.3 * light, 0, 1)


def _masonry(rng, u, v, n: int, brick: bool, grout: float):
    """Tiles (n x n) or bricks (n x 2n, odd rows shifted by half): 0 in the grout, a per-unit shade elsewhere."""
    nx, ny = n, (2 * n if brick else n)
    y = v * ny
    row = np.floor(y)
    x = u * nx + (0.5 * (row % 2) if brick else 0.0)
    col = np.floor(x) % nx
    shade = rng.uniform(0.6, 1.0, (ny, nx))[row.astype(int) % ny, col.astype(int)]
    fx, fy = x - np.floor(x), y - row
    gx, gy = grout, grout * ny / nx
    return np.where((fx < gx) | (fx > 1 - gx) | (fy < gy) | (fy > 1 - gy), 0.0, shade)


def _tiles(rng, u, v, res, n):
    return np.clip(_masonry(rng, u, v, n, False, 0.03) + 0.08 * (fbm(rng, res, 32) - 0.5), 0, 1)


def _brick(rng, u, v, res, n):
    return np.clip(_masonry(rng, u, v, n, True, 0.04) * (0.8 + 0.2 * fbm(rng, res, 64)), 0, 1)


def _fabric(rng, u, v, res, n):
    """Plain weave: warp and weft threads alternating over and under."""
    k = 4 * n
    over = ((np.floor(u * k) + np.floor(v * k)) % 2).astype(bool)
    across = np.sin(np.pi * (v * k % 1.0)) ** 0.5  # a thread's round profile
    along = np.sin(np.pi * (u * k % 1.0)) ** 0.5
    return np.clip(np.where(over, across, along) * (0.75 + 0.25 * fbm(rng, res, 16)), 0, 1)


def _plaster(rng, u, v, res, n):
    """Painted plaster: low-contrast blotches and fine grit (enough texture for a matcher, still a wall)."""
    grit = fbm(rng, res, 128, octaves=2)  # grit = fbm * 0.6 + noise * 0.4, then as below, in place (the same bits)
    grit *= 0.6
    grit += periodic_value_noise(rng, res, max(2, res // 4)) * 0.4
    w = fbm(rng, res, max(2, n))  # clip(0.55 + 0.5 (fbm - 0.5) + 0.35 (grit - 0.5), 0, 1)
    w -= 0.5
    w *= 0.5
    w += 0.55
    grit -= 0.5
    grit *= 0.35
    w += grit
    return np.clip(w, 0, 1, out=w)


def _paper(rng, u, v, res, n):
    """Paper or cardboard with printed lines of text (Pillow's own font), as on labels and boxes."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.new("L", (res, res), 255)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    letters = np.array(list("ABCDEFGHIJKLMNOPQRSTUVWXYZ abcdefghijklmnopqrstuvwxyz 0123456789"))
    line_h = max(8, res // (4 * n))
    for y in range(2, res - line_h, line_h + 2):
        text = "".join(rng.choice(letters, int(rng.integers(8, 40))))
        draw.text((int(rng.integers(2, 12)), y), text, fill=int(rng.integers(0, 90)), font=font)
    ink = np.asarray(img, dtype=np.float64) / 255.0
    return np.clip(ink * (0.85 + 0.15 * fbm(rng, res, 32)), 0, 1)


# Procedural families beyond two-colour patterns: w in [0, 1] blends colors[0] (w = 0) into colors[1].
_PATTERNS = {
    "wood": _wood,
    "marble": _marble,
    "granite": _granite,
    "tiles": _tiles,
    "brick": _brick,
    "fabric": _fabric,
    "plaster": _plaster,
    "paper": _paper,
}


def texture_image(tex: Texture, base_dir: str | None = None) -> np.ndarray:
    """(res, res, 3) float32 linear RGB. Row 0 is the top of the image (v = 1). Read-only: the last few are
    kept, since a scene's walls, or a table's top and legs, share one texture and each backend asks per
    object."""
    return cached_image(*texture_job(tex, base_dir))


def texture_job(tex: Texture, base_dir: str | None = None) -> tuple:
    """(the cache's key, the function making the image): what `cached_image` and `images_held` take."""
    return ("texture", repr(tex), base_dir), lambda: _texture_image(tex, base_dir)


_CACHE: dict[tuple, np.ndarray] = {}
CACHE_SIZE = 12
_HELD: dict[tuple, np.ndarray] = {}  # what `images_held` made, for the block it holds them over
_LOCK = threading.Lock()  # the labels' thread (cut-outs) asks beside the renderer's translation


def cached_image(key: tuple, make) -> np.ndarray:
    """The image `make()` gives for `key`, read-only; the last CACHE_SIZE asked for are kept."""
    with _LOCK:
        img = _HELD.get(key)
        if img is None and key in _CACHE:
            img = _CACHE[key] = _CACHE.pop(key)  # most recently used last
    if img is not None:
        return img
    img = make()  # outside the lock: two threads asking at once make the same pixels twice, nothing worse
    img.setflags(write=False)
    _keep(key, img)
    return img


def _keep(key: tuple, img: np.ndarray) -> None:
    with _LOCK:
        _CACHE[key] = img
        while len(_CACHE) > CACHE_SIZE:
            del _CACHE[next(iter(_CACHE))]


@contextmanager
def images_held(jobs: dict, threads: int | None = None):
    """Makes the images `jobs` names (key -> make, as `cached_image` takes them) that are not cached, `threads`
    at a time (default: the usable cores, at most 4), and holds every one over the block: a scene's translation
    asks for each once per mesh, and a room holds more than CACHE_SIZE. The maps are pure functions of their
    fields (each draws from its own seed), so the order they are made in changes no bit. Numpy's loops, Pillow
    and the noise kernels let go of the interpreter's lock, so a renderer's one-process translation, which
    left a core idle, uses both."""
    with _LOCK:
        todo = {k: make for k, make in jobs.items() if k not in _CACHE and k not in _HELD}
    threads = threads or min(4, usable_cpus())
    if len(todo) > 1 and threads > 1:
        with ThreadPoolExecutor(threads) as pool:
            made = dict(zip(todo, pool.map(lambda make: make(), todo.values())))
    else:
        made = {k: make() for k, make in todo.items()}
    for img in made.values():
        img.setflags(write=False)
    with _LOCK:
        _HELD.update(made)
    try:
        yield
    finally:
        for key, img in made.items():  # into the cache, as if asked for one by one
            with _LOCK:
                _HELD.pop(key, None)
            _keep(key, img)


def clear_image_cache() -> None:
    """Forget the images kept (benches time each scene as a worker's first sight of its textures)."""
    with _LOCK:
        _CACHE.clear()


def _texture_image(tex: Texture, base_dir: str | None = None) -> np.ndarray:
    res = tex.resolution
    c0, c1 = np.asarray(tex.colors[0], np.float64), np.asarray(tex.colors[1], np.float64)
    v, u = np.meshgrid((np.arange(res)[::-1] + 0.5) / res, (np.arange(res) + 0.5) / res, indexing="ij")
    if tex.kind == "checker":
        n = max(1, int(round(tex.scale)))  # whole cells so the texture tiles seamlessly
        w = ((np.floor(u * n) + np.floor(v * n)) % 2).astype(np.float64)
    elif tex.kind == "stripes":
        n = max(1, int(round(tex.scale)))
        a = np.deg2rad(tex.angle)
        # Only angles whose direction has integer period counts tile exactly; round to 0/90 degrees otherwise.
        phase = u if abs(np.cos(a)) >= abs(np.sin(a)) else v
        w = 0.5 + 0.5 * np.sin(2 * np.pi * n * phase)
    elif tex.kind == "noise":
        # five fractal octaves (fbm's): fine detail gives stereo matching something to hold on to
        w = fbm(np.random.default_rng(tex.seed), res, max(2, int(round(tex.scale))))
        w = np.clip((w - w.mean()) * 2.5 + 0.5, 0, 1)
    elif tex.kind in PRINT_KINDS:
        return print_image(tex)
    elif tex.kind in _PATTERNS:
        w = _PATTERNS[tex.kind](np.random.default_rng(tex.seed), u, v, res, max(1, int(round(tex.scale))))
    elif tex.kind == "image":
        from pathlib import Path

        from PIL import Image

        p = Path(tex.path)
        if base_dir is not None and not p.is_absolute():
            p = Path(base_dir) / p
        try:
            src = p
            if tex.image is not None:  # an image inside a glTF asset
                import io

                from clearstereo.gltf import read_gltf

                src = io.BytesIO(read_gltf(p).image_bytes(tex.image)[0])
            img = Image.open(src).convert("RGB").resize((res, res), Image.BICUBIC)
        except (OSError, ValueError) as e:
            raise ValueError(f"texture.path: cannot read image {str(p)!r}: {e}") from None
        srgb = np.asarray(img, dtype=np.float64) / 255.0
        return (srgb_to_linear(srgb) * np.asarray(tex.factor)).astype(np.float32)
    else:  # pragma: no cover - Literal-checked on load
        raise ValueError(f"texture.kind: unknown {tex.kind!r}")
    # c0 (1 - w) + c1 w, channel by channel (the same operations, without (res, res, 3) float64 temporaries)
    rest, out = 1 - w, np.empty((*w.shape, 3), np.float32)
    for c in range(3):
        mix = c0[c] * rest
        mix += c1[c] * w
        out[..., c] = mix
    return out


def gltf_image(path: str, image: int | None, res: int | None = None, mode: str = "RGB") -> np.ndarray:
    """(H, W, 3) float64 in [0, 1] of image `image` inside a glTF file (None: the image file at `path`), as
    stored (no sRGB decoding); resampled to (res, res) when `res` is given; (H, W, 4) for mode "RGBA" (an
    image without alpha reads alpha 1)."""
    import io

    from PIL import Image

    from clearstereo.gltf import read_gltf

    try:
        src = path if image is None else io.BytesIO(read_gltf(path).image_bytes(image)[0])
        img = Image.open(src).convert(mode)
    except (OSError, ValueError) as e:
        raise ValueError(f"{path}: cannot read image{'' if image is None else f' {image}'}: {e}") from None
    return np.asarray(img if res is None else img.resize((res, res), Image.BILINEAR), dtype=np.float64) / 255.0
