"""Roughness, normal and alpha maps as float32 images (both backends receive the same pixels): brushed, scratched
and smudged roughness, ripple, hammered and orange-peel bumps, or a glTF file's own textures; and the opacity
of a cut-out at a surface point, as the labels look it up. Row 0 is v = 1."""

from __future__ import annotations

import numpy as np

from clearstereo.materials.noise import fbm, periodic_value_noise
from clearstereo.materials.spec import AlphaMap, BumpMap, RoughnessMap
from clearstereo.materials.textures import cached_image, gltf_image, images_held, texture_job


def _brushed(rng, res: int, n: int) -> np.ndarray:
    """Brushing marks: fine streaks running along u (rows of the image vary, columns barely)."""
    # clip((streaks - mean) * 3 + 0.5, 0, 1) of streaks = noise * 0.6 + noise * 0.4, in place (the same bits)
    streaks = periodic_value_noise(rng, res, min(res, 48 * n), 2)
    streaks *= 0.6
    streaks += periodic_value_noise(rng, res, min(res, 12 * n), 4) * 0.4
    streaks -= streaks.mean()
    streaks *= 3.0
    streaks += 0.5
    return np.clip(streaks, 0, 1, out=streaks)


def _scratched(rng, res: int, n: int) -> np.ndarray:
    """Thin straight scratches at random angles, drawn wrapped so the tile stays seamless."""
    from PIL import Image, ImageDraw

    img = Image.new("L", (res, res), 0)
    draw = ImageDraw.Draw(img)
    for _ in range(12 * n):
        x, y = rng.uniform(0, res, 2)
        a, length = rng.uniform(0, np.pi), rng.uniform(0.05, 0.4) * res
        dx, dy = np.cos(a) * length / 2, np.sin(a) * length / 2
        shade = int(rng.integers(120, 256))
        for ox in (-res, 0, res):
            for oy in (-res, 0, res):
                draw.line([(x - dx + ox, y - dy + oy), (x + dx + ox, y + dy + oy)], fill=shade, width=1)
    return np.asarray(img, dtype=np.float64) / 255.0


def _smudged(rng, res: int, n: int) -> np.ndarray:
    """Smudges and fingerprints: soft blotches of a greasy, rougher film over a cleaner surface."""
    t = fbm(rng, res, max(2, n), octaves=4)
    t -= 0.52
    t /= 0.18
    np.clip(t, 0, 1, out=t)
    s = 2 * t
    np.subtract(3, s, out=s)
    t *= t
    t *= s  # t * t * (3 - 2 t), in place (the same operations)
    return t


def _stamp(out: np.ndarray, centre, reach: float, mark) -> None:
    """Draws one mark into the wrapped tile where it reaches (within `reach` pixels of `centre`, seamless across
    the tile's edges): `mark(dx, dy)` of the pixels' offsets from the centre, kept where it is the larger."""
    res = out.shape[0]
    r = int(np.ceil(reach))
    cx, cy = int(np.floor(centre[0])), int(np.floor(centre[1]))
    xs, ys = np.arange(cx - r, cx + r + 2), np.arange(cy - r, cy + r + 2)
    dx, dy = np.meshgrid(xs - centre[0], ys - centre[1])
    rows, cols = np.ix_(ys % res, xs % res)
    out[rows, cols] = np.maximum(out[rows, cols], mark(dx, dy))


def _turned(dx, dy, scale=(1.0, 1.0), angle: float = 0.0):
    c, s = np.cos(angle), np.sin(angle)
    return (c * dx + s * dy) / scale[0], (-s * dx + c * dy) / scale[1]


def _fingerprints(rng, res: int, n: int) -> np.ndarray:
    """Fingerprints: elliptical pads of ridges (a whorl's rings, 0.4-0.5 mm apart on a 1:1 tile of a few cm),
    each fading out towards its edge and broken where the finger barely touched."""
    out = np.zeros((res, res))
    for _ in range(3 * n):
        size = res * rng.uniform(0.05, 0.09)
        centre = rng.uniform(0, res, 2)
        stretch, angle = rng.uniform(1.2, 1.5), rng.uniform(0, np.pi)
        freq, strength = rng.uniform(7.0, 10.0), rng.uniform(0.6, 1.0)

        def pad(dx, dy, size=size, stretch=stretch, angle=angle, freq=freq, strength=strength):
            u, v = _turned(dx, dy, (size, size * stretch), angle)
            d = np.hypot(u, v)
            ridges = 0.5 + 0.5 * np.cos(2 * np.pi * d * freq + 3.0 * np.arctan2(v, u) / (2 * np.pi))
            return ridges * np.clip(1.0 - d, 0.0, 1.0) ** 0.5 * strength

        _stamp(out, centre, size * stretch, pad)
    broken = np.clip((fbm(rng, res, 8, octaves=3) - 0.35) / 0.3, 0, 1)
    return out * broken


def _dust(rng, res: int, n: int) -> np.ndarray:
    """Dust: specks of one to a few pixels, a fine haze between them."""
    out = np.zeros((res, res))
    count = int(40 * n * (res / 256) ** 2)
    ys, xs = rng.integers(0, res, count), rng.integers(0, res, count)
    out[ys, xs] = rng.uniform(0.5, 1.0, count)
    big = rng.random(count) < 0.2
    for dy, dx in ((0, 1), (1, 0), (1, 1)):
        out[(ys[big] + dy) % res, (xs[big] + dx) % res] = np.maximum(out[(ys[big] + dy) % res, (xs[big] + dx) % res], 0.7)
    return np.clip(out + 0.15 * fbm(rng, res, max(2, n), octaves=3), 0, 1)


def _water_spots(rng, res: int, n: int) -> np.ndarray:
    """Dried water spots: rings of the residue at each drop's edge, a faint film inside."""
    out = np.zeros((res, res))
    for _ in range(6 * n):
        r = res * rng.uniform(0.01, 0.035)
        centre = rng.uniform(0, res, 2)
        squash = rng.uniform(0.85, 1.15)

        def spot(dx, dy, r=r, squash=squash):
            d = np.hypot(*_turned(dx, dy, (r, r * squash)))
            return np.minimum(np.exp(-(((d - 1.0) / 0.12) ** 2)) + 0.25 * (d < 1.0), 1.0)

        _stamp(out, centre, 1.5 * r * max(squash, 1.0), spot)
    return out


def _etched(rng, res: int, shape: str) -> np.ndarray:
    """Etching and frosting: a band round the object, a frosted heart, or a star in a ring (a logo), as a soft-edged
    mask placed once on the tile."""
    if shape == "band":
        y = np.arange(res)[:, None] * np.ones((1, res))
        c, w = rng.uniform(0.15, 0.4) * res, rng.uniform(0.03, 0.1) * res
        return np.clip((w - np.abs(y - c)) / 1.5, 0, 1)
    size = rng.uniform(0.06, 0.12) * res
    centre = (rng.uniform(0, res), rng.uniform(0.2, 0.4) * res)
    out = np.zeros((res, res))

    def heart(dx, dy):  # the heart curve (x^2 + y^2 - 1)^3 = x^2 y^3, filled, its edge soft over ~1.5 px
        x, y = 1.2 * dx / size, -1.2 * dy / size + 0.1  # image rows run down: the shape's +y up
        f = (x * x + y * y - 1.0) ** 3 - x * x * y**3
        return np.clip(-f / np.maximum(np.abs(np.gradient(f, axis=1)) + np.abs(np.gradient(f, axis=0)), 1e-9) / 1.5, 0, 1)

    def logo(dx, dy):  # a five-pointed star, one point up, in a ring
        u, v = dx / size, -dy / size
        d, a = np.hypot(u, v), np.arctan2(v, u)
        star = 0.3 + 0.45 * np.abs(np.cos(2.5 * (a - np.pi / 2))) ** 3
        ring = np.clip((0.08 - np.abs(d - 0.95)) * size / 1.5, 0, 1)
        return np.maximum(np.clip((star - d) * size / 1.5, 0, 1), ring)

    _stamp(out, centre, 1.3 * size, heart if shape == "heart" else logo)
    return out


_ROUGHNESS_PATTERNS = {
    "brushed": _brushed,
    "scratched": _scratched,
    "smudged": _smudged,
    "fingerprints": _fingerprints,
    "dust": _dust,
    "water_spots": _water_spots,
    "etched_band": lambda rng, res, n: _etched(rng, res, "band"),
    "frosted_heart": lambda rng, res, n: _etched(rng, res, "heart"),
    "etched_logo": lambda rng, res, n: _etched(rng, res, "logo"),
}


def roughness_image(base: float, rm: RoughnessMap) -> np.ndarray:
    """(res, res) float32 GGX alpha: `base` where the pattern is 0, rm.high where it is 1 (an image: (high * its
    green channel)^2, glTF's metallic-roughness texture). Row 0 is v = 1. Read-only, kept as textures are."""
    return cached_image(*_roughness_job(base, rm))


def _roughness_job(base: float, rm: RoughnessMap) -> tuple:
    return ("roughness", float(base), repr(rm)), lambda: _roughness_image(base, rm)


def _roughness_image(base: float, rm: RoughnessMap) -> np.ndarray:
    if rm.kind == "image":
        return np.clip((rm.high * gltf_image(rm.path, rm.image, rm.resolution)[..., 1]) ** 2, 1e-3, 1.0).astype(np.float32)
    w = _ROUGHNESS_PATTERNS[rm.kind](np.random.default_rng(rm.seed), rm.resolution, max(1, int(round(rm.scale))))
    w = (rm.high - base) * w
    w += base
    return np.clip(w, 1e-3, 1.0, out=w).astype(np.float32)  # base + (high - base) w, clipped: one image's memory


def _ripple(rng, res: int, n: int) -> np.ndarray:
    """Patterned glass: rounded ridges along u, slightly wavy."""
    v = (np.arange(res)[::-1, None] + 0.5) / res
    wobble = periodic_value_noise(rng, res, max(2, n // 2), max(2, n // 2))
    return 0.5 + 0.5 * np.sin(2 * np.pi * (n * v + 0.3 * wobble))


def _hammered(rng, res: int, n: int) -> np.ndarray:
    """Hammer dents: round depressions at jittered cell centres (periodic), overlapping."""
    grid = (np.arange(res) + 0.5) / res
    u, v = np.meshgrid(grid, grid[::-1])
    h = np.zeros((res, res))
    centres = (np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2) + rng.uniform(0.1, 0.9, (n * n, 2))) / n
    radius = 0.6 / n
    k = int(np.ceil(radius * res)) + 2  # a dent reaches this many pixels from its centre
    for cu, cv in centres:
        # only the window around the dent (wrapped: the tile stays seamless); the same values as over the whole image
        if 2 * k + 1 < res:
            cols = np.arange(int(cu * res) - k, int(cu * res) + k + 1) % res
            rows = np.arange(res - 1 - int(cv * res) - k, res - 1 - int(cv * res) + k + 1) % res
            win = np.ix_(rows, cols)
        else:
            win = (slice(None), slice(None))
        du = (u[win] - cu + 0.5) % 1.0 - 0.5
        dv = (v[win] - cv + 0.5) % 1.0 - 0.5
        d2 = (du * du + dv * dv) / radius**2
        h[win] = np.minimum(h[win], np.where(d2 < 1, -((1 - d2) ** 2), 0.0))
    return h + 1.0


def _orange_peel(rng, res: int, n: int) -> np.ndarray:
    return fbm(rng, res, max(2, 4 * n), octaves=2)


_BUMP_PATTERNS = {"ripple": _ripple, "hammered": _hammered, "orange_peel": _orange_peel}
BUMP_SLOPE = 0.15  # the steepest slope (rise over run within a feature) at strength 1


def _normal_map_image(bm: BumpMap) -> np.ndarray:
    """A glTF normal texture (stored linearly, 0.5 + 0.5 n, +y towards the image's top: our v), its slopes
    scaled by `strength`, resampled to the map's resolution."""
    n = gltf_image(bm.path, bm.image, bm.resolution) * 2.0 - 1.0
    n[..., :2] *= bm.strength
    n[..., 2] = np.maximum(n[..., 2], 1e-3)  # never below the surface
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return (0.5 + 0.5 * n).astype(np.float32)


def normal_image(bm: BumpMap) -> np.ndarray:
    """(res, res, 3) float32 tangent-space normal map, OpenGL convention (x along u, y along v, z out), encoded
    as 0.5 + 0.5 n. Row 0 is v = 1. Normals come from the height field's periodic central differences, scaled
    so the mean feature slope is BUMP_SLOPE * strength. Read-only, kept as textures are."""
    return cached_image(*_normal_job(bm))


def _normal_job(bm: BumpMap) -> tuple:
    return ("normal", repr(bm)), lambda: _normal_image(bm)


def _normal_image(bm: BumpMap) -> np.ndarray:
    if bm.kind == "image":
        return _normal_map_image(bm)
    res, n = bm.resolution, max(1, int(round(bm.scale)))
    h = _BUMP_PATTERNS[bm.kind](np.random.default_rng(bm.seed), res, n)
    dh_du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) / 2
    dh_dv = -(np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) / 2  # rows run down, v runs up
    mean = np.sqrt(dh_du**2 + dh_dv**2).mean()
    k = BUMP_SLOPE * bm.strength / max(mean, 1e-12)
    # n = (-k dh_du, -k dh_dv, 1) / |n|, encoded 0.5 + 0.5 n: channel by channel, each operation as numpy's
    # norm over the stacked channels does it ((x^2 + y^2) + 1^2), without the (res, res, 3) float64 stacks
    x, y = -k * dh_du, -k * dh_dv
    length = x * x
    length += y * y
    length += 1.0
    np.sqrt(length, out=length)
    out = np.empty((*h.shape, 3), np.float32)
    for c, part in enumerate((x, y, np.ones_like(h))):
        part /= length
        part *= 0.5
        part += 0.5
        out[..., c] = part
    return out


def alpha_image(am: AlphaMap) -> np.ndarray:
    """(H, W) float32 opacity at the image's own resolution: factor x its alpha channel; with a cutoff, already
    0 or 1 (what the renderers draw and the labels see are then the same texels)."""
    return cached_image(*_alpha_job(am))  # the labels ask once per view and layer


def _alpha_job(am: AlphaMap) -> tuple:
    return ("alpha", repr(am)), lambda: _alpha_image(am)


def material_maps(materials):
    """A context holding every colour, roughness, normal and cut-out image of `materials` over its block, made
    on every core at its start (textures.images_held): what a renderer's scene translation asks for."""
    jobs = []
    for m in materials:
        jobs += [texture_job(m.texture)] if m.texture is not None else []
        jobs += [_roughness_job(m.roughness, m.roughness_map)] if m.roughness_map is not None else []
        jobs += [_normal_job(m.bump_map)] if m.bump_map is not None else []
        jobs += [_alpha_job(m.alpha_map)] if m.alpha_map is not None else []
    return images_held(dict(jobs))


def _alpha_image(am: AlphaMap) -> np.ndarray:
    a = am.factor * gltf_image(am.path, am.image, mode="RGBA")[..., 3]
    if am.cutoff is not None:
        a = (a >= am.cutoff).astype(np.float64)
    return a.astype(np.float32)


def opacity_at(am: AlphaMap, uv: np.ndarray) -> np.ndarray:
    """The opacity at texture coordinates `uv` (N, 2), repeating, looked up as Cycles and Mitsuba do: the texel
    under the point (nearest), or the bilinear blend of the four texel centres around it."""
    img = alpha_image(am)
    h, w = img.shape
    u = uv[:, 0] - np.floor(uv[:, 0])
    v = uv[:, 1] - np.floor(uv[:, 1])
    x, y = u * w, (1.0 - v) * h  # row 0 is v = 1
    if am.filter == "nearest":
        return img[np.minimum(y.astype(np.int64), h - 1), np.minimum(x.astype(np.int64), w - 1)].astype(np.float64)
    x0, y0 = np.floor(x - 0.5), np.floor(y - 0.5)
    fx, fy = x - 0.5 - x0, y - 0.5 - y0
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    xi, yi = (x0 % w, (x0 + 1) % w), (y0 % h, (y0 + 1) % h)
    texel = lambda r, c: img[r, c].astype(np.float64)  # noqa: E731 - only the texels looked at, in float64
    top = texel(yi[0], xi[0]) * (1 - fx) + texel(yi[0], xi[1]) * fx
    bottom = texel(yi[1], xi[0]) * (1 - fx) + texel(yi[1], xi[1]) * fx
    return top * (1 - fy) + bottom * fy
