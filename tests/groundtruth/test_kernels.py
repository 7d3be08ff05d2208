"""The ray caster's compiled loops (groundtruth.kernels) give the same bits as the numpy they replaced, written
here as the reference: any change of arithmetic order would change ground truth files that must stay
byte-identical for a seed. `_dot` is numpy's einsum("ij,ij->i") over three products in the order its SIMD
lanes sum them on x86-64, (x0 + x2) + x1, written out so that the reference does not depend on the CPU."""

import numpy as np

from clearstereo.groundtruth.kernels import cells_near, nearest_fresh, remember
from clearstereo.groundtruth.raycast import RayCaster
from clearstereo.scenes.geometry.mesh import TriangleMesh


def _dot(a, b):
    return (a[:, 0] * b[:, 0] + a[:, 2] * b[:, 2]) + a[:, 1] * b[:, 1]


def _moller_trumbore(tri, o, d):
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(d, e2)
    det = _dot(p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - tri[:, 0]
        u = _dot(s, p) * inv
        q = np.cross(s, e1)
        v = _dot(d, q) * inv
        t = _dot(e2, q) * inv
    ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1)
    return np.where(ok, t, np.inf)


def _triangles(rng, n, degenerate=0):
    tri = rng.normal(size=(n, 3, 3)) * 0.3 + rng.uniform(-1, 1, size=(n, 1, 3))
    tri[:degenerate, 2] = tri[:degenerate, 0] + 0.5 * (tri[:degenerate, 1] - tri[:degenerate, 0])  # collinear
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    return tri, normal


def _edge_normals(tri, n):
    """Per triangle, the unit in-plane normal of each edge (vertex e to e+1), pointing away from the third
    vertex whatever the winding (the grid's numpy before it was compiled)."""
    out = np.empty_like(tri)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        o = np.cross(tri[:, b] - tri[:, a], n)
        o *= np.sign(_dot(o, tri[:, a] - tri[:, 3 - a - b]))[:, None]
        out[:, a] = o / np.maximum(np.linalg.norm(o, axis=1, keepdims=True), 1e-300)
    return out


def test_near_hits_are_every_crossing_in_the_window_bit_for_bit():
    """RayCaster.near_hits (the grid's candidates, the plane test, Moller-Trumbore, compiled) against the
    numpy of the same tests over every ray and every triangle: the same crossings, the same t bits."""
    rng = np.random.default_rng(0)
    tri, normal = _triangles(rng, 400)
    caster = RayCaster([TriangleMesh(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))])
    n = 300
    aim = np.einsum("rk,rkj->rj", rng.dirichlet((1, 1, 1), n), tri[rng.integers(0, len(tri), n)])
    o = rng.uniform(-2, 2, size=(n, 3))
    d = aim - o  # through a point of some triangle at t = 1
    t_lo, t_hi = 1 - rng.uniform(0, 0.05, n), 1 + rng.uniform(0, 0.05, n)
    ray, prim, t = caster.near_hits(o, d, t_lo, t_hi)

    half = 0.5 * (t_hi - t_lo) * np.linalg.norm(d, axis=1)
    mid = o + (0.5 * (t_lo + t_hi))[:, None] * d
    r, p = np.repeat(np.arange(n), len(tri)), np.tile(np.arange(len(tri)), n)
    keep = np.abs(_dot(normal[p], mid[r]) - _dot(normal, tri[:, 0])[p]) <= half[r] * 1.01 + 1e-12
    r, p = r[keep], p[keep]
    want = _moller_trumbore(tri[p], o[r], d[r])
    ok = (want >= t_lo[r]) & (want <= t_hi[r])
    assert ok.sum() > n and len(np.unique(r[ok])) == n  # every ray finds its triangle, some find more
    order = np.lexsort((prim, ray))
    np.testing.assert_array_equal(ray[order], r[ok])
    np.testing.assert_array_equal(prim[order], p[ok])
    assert t[order].tobytes() == want[ok].tobytes()


def test_plane_distances_are_numpys_bit_for_bit():
    rng = np.random.default_rng(3)
    tri, _ = _triangles(rng, 50, degenerate=5)
    caster = RayCaster([TriangleMesh(tri.reshape(-1, 3), np.arange(3 * len(tri)).reshape(-1, 3))])
    prim = rng.integers(-1, len(tri), 500)
    o, d = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    n = caster.normal[np.maximum(prim, 0)]
    with np.errstate(divide="ignore", invalid="ignore"):
        want = np.where(prim >= 0, _dot(n, caster.v0[np.maximum(prim, 0)] - o) / _dot(n, d), np.inf)
    assert caster.exact_t(prim, o, d).tobytes() == want.tobytes()


def test_nearest_fresh_skips_seen_faces_and_breaks_ties_by_object_then_triangle():
    rng = np.random.default_rng(1)
    n_rays, m = 200, 3000
    owner = rng.integers(0, 5, 60)
    ray = rng.integers(10, n_rays, m)  # rays 0-9 have no candidate but ray 5, whose 40 were all crossed before
    prim = rng.integers(0, 60, m)
    t = rng.integers(0, 6, m) * 0.25  # many exact ties
    seen_prim = np.where(rng.random((n_rays, 16)) < 0.5, rng.integers(0, 60, (n_rays, 16)), -1)
    seen_t = rng.integers(0, 6, (n_rays, 16)) * 0.25
    seen_prim[5, :], prim[:40] = np.arange(16), np.arange(40) % 16
    same = np.full(n_rays, 1e-9)
    got = nearest_fresh(n_rays, ray, prim, t, owner, seen_prim, seen_t, same)

    sp = seen_prim[ray]
    repeat = (sp == prim[:, None]) | (
        (sp >= 0) & (owner[np.maximum(sp, 0)] == owner[prim][:, None]) & (np.abs(seen_t[ray] - t[:, None]) <= same[ray, None])
    )
    fresh = ~repeat.any(1)
    r, p, tt = ray[fresh], prim[fresh], t[fresh]
    order = np.lexsort((p, owner[p], tt, r))
    r, p = r[order], p[order]
    first = np.r_[True, r[1:] != r[:-1]]
    want = np.full(n_rays, -1)
    want[r[first]] = p[first]
    assert (want >= 0).sum() > 100 and (want[:10] == -1).all()
    np.testing.assert_array_equal(got, want)


def test_grid_cells_are_those_the_numpy_enumeration_kept():
    rng = np.random.default_rng(2)
    tri, normal = _triangles(rng, 80)
    tri[:10] *= 6.0  # a few large triangles span many cells
    cell, margin = 0.2, 0.01
    a = np.floor((tri.min(1) - margin) / cell).astype(np.int64)
    count = np.floor((tri.max(1) + margin) / cell).astype(np.int64) - a + 1
    offset = 1 << 20
    owner, key = cells_near(a, count, tri, normal, cell, cell * 0.8661 + margin, offset)

    total = count.prod(1)
    o = np.repeat(np.arange(len(tri)), total)
    k = np.arange(len(o)) - np.repeat(np.cumsum(total) - total, total)
    cx, rest = k % count[o, 0], k // count[o, 0]
    cy, cz = rest % count[o, 1], rest // count[o, 1]
    cells = a[o] + np.stack([cx, cy, cz], 1)
    p, r = (cells + 0.5) * cell, cell * 0.8661 + margin
    keep = np.abs(_dot(normal[o], p - tri[o, 0])) <= r
    edges = _edge_normals(tri, normal)
    for e in range(3):
        keep &= _dot(edges[o, e], p - tri[o, e]) <= r
    assert 0 < keep.sum() < len(keep)  # the test prunes, and keeps some
    np.testing.assert_array_equal(owner, o[keep])
    ijk = cells[keep] + offset
    np.testing.assert_array_equal(key, (ijk[:, 0] << 42) | (ijk[:, 1] << 21) | ijk[:, 2])


def test_remember_keeps_the_walking_rays_newest_face_first_in_place():
    rng = np.random.default_rng(4)
    n, recent = 500, 16
    seen_prim, seen_t = rng.integers(-1, 100, (n, recent)), rng.random((n, recent))
    prim, t, keep = rng.integers(-1, 100, n), rng.random(n), rng.random(n) < 0.6
    want_prim = np.concatenate([prim[:, None], seen_prim[:, :-1]], 1)[keep]
    want_t = np.concatenate([t[:, None], seen_t[:, :-1]], 1)[keep]
    kept = remember(seen_prim, seen_t, prim, t, keep)
    assert kept == keep.sum()
    np.testing.assert_array_equal(seen_prim[:kept], want_prim)
    assert seen_t[:kept].tobytes() == want_t.tobytes()
