"""The procedural maps keep their bits while they get faster: the compiled value noise against numpy's gathers,
each map written in place against its plain expression, and a scene's maps made on every core equal to those made
one by one (a dataset rendered again draws the same pixels)."""

from __future__ import annotations

import numpy as np
import pytest

from clearstereo.materials import surface_maps, textures
from clearstereo.materials.noise import fbm, periodic_value_noise
from clearstereo.materials.spec import BUMP_KINDS, ROUGHNESS_KINDS, TEXTURE_KINDS, BumpMap, Material, RoughnessMap, Texture


def numpy_value_noise(rng, res, cells, cells_x=None):
    """The noise as numpy gathers it: rows interpolated from the grid, then columns from the rows."""
    cells_x = cells if cells_x is None else cells_x
    grid = rng.random((cells, cells_x))

    def axis(n):
        x = np.arange(res) * n / res
        i0 = np.floor(x).astype(int)
        f = x - i0
        return i0 % n, (i0 + 1) % n, f * f * (3 - 2 * f)

    (r0, r1, fr), (c0, c1, fc) = axis(cells), axis(cells_x)
    rows = grid[r0] * (1 - fr)[:, None] + grid[r1] * fr[:, None]
    return rows[:, c0] * (1 - fc) + rows[:, c1] * fc


def numpy_fbm(rng, res, cells, octaves=5, gain=0.55):
    cells = min(cells, res)
    w, amp, total = np.zeros((res, res)), 1.0, 0.0
    for _ in range(octaves):
        if cells > res:
            break
        w += amp * numpy_value_noise(rng, res, cells)
        total += amp
        amp *= gain
        cells *= 2
    return w / total


@pytest.mark.parametrize("res, cells, cells_x", [(128, 3, None), (200, 7, 2), (256, 256, 5), (96, 40, 96)])
def test_compiled_value_noise_is_numpys_bit_for_bit(res, cells, cells_x):
    a = periodic_value_noise(np.random.default_rng(4), res, cells, cells_x)
    b = numpy_value_noise(np.random.default_rng(4), res, cells, cells_x)
    assert a.dtype == b.dtype == np.float64 and a.tobytes() == b.tobytes()
    for cells, octaves in ((2, 5), (5, 3), (64, 4)):
        assert (
            fbm(np.random.default_rng(9), res, cells, octaves).tobytes()
            == numpy_fbm(np.random.default_rng(9), res, cells, octaves).tobytes()
        )
    assert not np.array_equal(a, periodic_value_noise(np.random.default_rng(5), res, cells, cells_x))  # the seed matters


def plain_wood(rng, u, v, res, n):
    """The wood pattern as one expression a step (what textures._wood computes in place)."""
    fibres = textures.fibres
    u, v = u[:1], v[:, :1]
    y = v * n
    board = np.floor(y).astype(int) % n
    local = y - np.floor(y)
    bend = fibres(rng, res, 2, 2 * n) * 0.7 + fibres(rng, res, 5, 6 * n) * 0.3
    arch = np.abs(np.sin(np.pi * (u * rng.integers(1, 3, n)[board] + rng.uniform(0, 1, n)[board])))
    rings = (local - 0.5) ** 2 * rng.uniform(8, 20, n)[board] + 1.2 * bend + 0.8 * arch + rng.uniform(0, 10, n)[board]
    f = rings * rng.uniform(1.5, 3.0, n)[board]
    f = f - np.floor(f)
    late = np.clip((f - 0.45) / 0.45, 0, 1) ** 1.5
    streaks = fibres(rng, res, 4, res // 16)
    grain = fibres(rng, res, 16, res // 2) * 0.6 + fibres(rng, res, 48, res // 4) * 0.4
    pores = np.clip((fibres(rng, res, 96, res // 2) - 0.75) / 0.1, 0, 1)
    w = 0.85 - 0.5 * late + 0.25 * (streaks - 0.5) + 0.35 * (grain - 0.5) - 0.15 * pores
    w *= rng.uniform(0.85, 1.05, n)[board]
    joint = np.minimum(local, 1 - local) < 0.004 * n
    ends = rng.uniform(0, 1, n)[board]
    butt = (np.abs(((u - ends + 0.5) % 1.0) - 0.5) < 0.0015) & (n > 2)
    return np.clip(np.where(joint | butt, 0.1, w), 0, 1)


def plain_plaster(rng, u, v, res, n):
    grit = fbm(rng, res, 128, octaves=2) * 0.6 + periodic_value_noise(rng, res, max(2, res // 4)) * 0.4
    return np.clip(0.55 + 0.5 * (fbm(rng, res, max(2, n)) - 0.5) + 0.35 * (grit - 0.5), 0, 1)


def plain_smudged(rng, res, n):
    t = np.clip((fbm(rng, res, max(2, n), octaves=4) - 0.52) / 0.18, 0, 1)
    return t * t * (3 - 2 * t)


def plain_brushed(rng, res, n):
    streaks = periodic_value_noise(rng, res, min(res, 48 * n), 2) * 0.6 + periodic_value_noise(rng, res, min(res, 12 * n), 4) * 0.4
    return np.clip((streaks - streaks.mean()) * 3.0 + 0.5, 0, 1)


def plain_normals(bm: BumpMap):
    h = surface_maps._BUMP_PATTERNS[bm.kind](np.random.default_rng(bm.seed), bm.resolution, max(1, int(round(bm.scale))))
    dh_du = (np.roll(h, -1, axis=1) - np.roll(h, 1, axis=1)) / 2
    dh_dv = -(np.roll(h, -1, axis=0) - np.roll(h, 1, axis=0)) / 2
    k = surface_maps.BUMP_SLOPE * bm.strength / max(np.sqrt(dh_du**2 + dh_dv**2).mean(), 1e-12)
    normal = np.stack([-k * dh_du, -k * dh_dv, np.ones_like(h)], -1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return (0.5 + 0.5 * normal).astype(np.float32)


@pytest.mark.parametrize("res, n, seed", [(128, 1, 0), (256, 3, 5), (200, 6, 11)])
def test_maps_in_place_equal_their_plain_expressions(res, n, seed):
    v, u = np.meshgrid((np.arange(res)[::-1] + 0.5) / res, (np.arange(res) + 0.5) / res, indexing="ij")
    for fast, plain in ((textures._wood, plain_wood), (textures._plaster, plain_plaster)):
        a, b = fast(np.random.default_rng(seed), u, v, res, n), plain(np.random.default_rng(seed), u, v, res, n)
        assert a.tobytes() == b.tobytes(), fast.__name__
    for kind, plain in (("smudged", plain_smudged), ("brushed", plain_brushed)):
        a = surface_maps._ROUGHNESS_PATTERNS[kind](np.random.default_rng(seed), res, n)
        assert a.tobytes() == plain(np.random.default_rng(seed), res, n).tobytes(), kind
        rm = RoughnessMap(kind=kind, high=0.45, scale=float(n), seed=seed, resolution=res)
        expect = np.clip(0.04 + (0.45 - 0.04) * plain(np.random.default_rng(seed), res, n), 1e-3, 1.0).astype(np.float32)
        assert surface_maps._roughness_image(0.04, rm).tobytes() == expect.tobytes(), kind
    for kind in ("hammered", "ripple", "orange_peel"):
        bm = BumpMap(kind=kind, strength=0.8, scale=float(2 * n + 1), seed=seed, resolution=res)
        assert surface_maps._normal_image(bm).tobytes() == plain_normals(bm).tobytes(), kind
    tex = Texture(kind="wood", colors=((0.1, 0.2, 0.3), (0.9, 0.5, 0.05)), scale=float(n), seed=seed, resolution=res)
    w = plain_wood(np.random.default_rng(seed), u, v, res, max(1, n))
    c0, c1 = np.asarray(tex.colors[0]), np.asarray(tex.colors[1])
    assert textures._texture_image(tex).tobytes() == (c0 * (1 - w[..., None]) + c1 * w[..., None]).astype(np.float32).tobytes()


def every_map_material(res: int = 128) -> list[Material]:
    """A material for each procedural texture, roughness-map and bump-map kind."""
    out = [
        Material(kind="diffuse", texture=Texture(kind=k, scale=4.0, seed=i, resolution=res))
        for i, k in enumerate(TEXTURE_KINDS)
        if k != "image"
    ]
    out += [
        Material(kind="dielectric", roughness=0.02, roughness_map=RoughnessMap(kind=k, high=0.4, scale=2.0, seed=i, resolution=res))
        for i, k in enumerate(ROUGHNESS_KINDS)
        if k != "image"
    ]
    out += [
        Material(kind="conductor", bump_map=BumpMap(kind=k, scale=5.0, seed=i, resolution=res))
        for i, k in enumerate(BUMP_KINDS)
        if k != "image"
    ]
    return out


def test_a_scenes_maps_made_on_every_core_equal_those_made_one_by_one():
    mats = every_map_material()
    assert len(mats) > textures.CACHE_SIZE  # more than the cache keeps: the block must hold them all

    def each(m):
        return [
            f(m)
            for f, field in (
                (lambda m: textures.texture_image(m.texture), "texture"),
                (lambda m: surface_maps.roughness_image(m.roughness, m.roughness_map), "roughness_map"),
                (lambda m: surface_maps.normal_image(m.bump_map), "bump_map"),
            )
            if getattr(m, field) is not None
        ]

    textures.clear_image_cache()
    alone = [[img.copy() for img in each(m)] for m in mats]
    textures.clear_image_cache()
    with surface_maps.material_maps(mats):
        held = [each(m) for m in mats]
        again = [each(m) for m in mats]
        assert all(a is b for x, y in zip(held, again) for a, b in zip(x, y))  # held: made once, handed out each time
    for x, y in zip(alone, held):
        assert len(x) == len(y) == 1 and x[0].tobytes() == y[0].tobytes() and not y[0].flags.writeable
    assert len(textures._CACHE) == textures.CACHE_SIZE  # after the block they join the cache as if asked for
    assert not textures._HELD
