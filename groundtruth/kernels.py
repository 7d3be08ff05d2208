"""The ray caster's inner loops, compiled (numba): the float64 crossings of rays with the candidate triangles
the grid gives them, the grid's cells, the nearest face not crossed before. Each (ray, candidate) pair is a few
dozen flops; written as numpy, gathering the operands cost more than the arithmetic, and held the interpreter's
lock that the renderer's scene translation needs (the ground truth runs beside it).

The arithmetic is numpy's, operation for operation (no fused multiply-add, no fast-math), so ground truth keeps
its bits. One order is numpy's own: `einsum("ij,ij->i")` over three products sums them as (x0 + x2) + x1 (its
SIMD lanes, measured on the x86-64 machines that made the reference data); `_dot` writes that order down, and
tests/groundtruth/test_kernels.py checks every kernel against the numpy it replaced."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(inline="always")
def _dot(a0, a1, a2, b0, b1, b2):
    return (a0 * b0 + a2 * b2) + a1 * b1


@njit(cache=True, nogil=True, error_model="numpy")
def window_crossings(grid, unit_normal, plane, tri, origins, dirs, half, t_lo, t_hi):
    """Every crossing of ray i with a triangle at t_lo[i] <= t <= t_hi[i]. Candidates: at each level of the
    grid (_TriangleGrid.packed), the triangles listed in the cell of the window's midpoint. Then the cheap
    test of the plane's distance from the midpoint (half[i]: the window's half length), then Moller-Trumbore
    (edges and vertices count). Returns (ray, primitive, t), ray by ray."""
    cells, level_first, keys, first, tri_ids, offset = grid
    cap = 16 * len(origins) + 16
    ray, prim, hit_t = np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap, np.float64)
    last_key, last_row = np.full(len(cells), -1, np.int64), np.full(len(cells), -1, np.int64)
    n = 0
    for i in range(len(origins)):
        o0, o1, o2 = origins[i, 0], origins[i, 1], origins[i, 2]
        d0, d1, d2 = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        t_mid = 0.5 * (t_lo[i] + t_hi[i])
        m0, m1, m2 = o0 + t_mid * d0, o1 + t_mid * d1, o2 + t_mid * d2
        reach = half[i] * 1.01 + 1e-12
        for lev in range(len(cells)):
            c = cells[lev]
            key = (
                ((np.int64(np.floor(m0 / c)) + offset) << 42)
                | ((np.int64(np.floor(m1 / c)) + offset) << 21)
                | (np.int64(np.floor(m2 / c)) + offset)
            )
            if key != last_key[lev]:  # neighbouring rays mostly ask for the same cell
                lo, hi = level_first[lev], level_first[lev + 1]
                while lo < hi:  # the cell's row among the level's sorted keys
                    half_way = (lo + hi) >> 1
                    if keys[half_way] < key:
                        lo = half_way + 1
                    else:
                        hi = half_way
                last_key[lev], last_row[lev] = key, lo if lo < level_first[lev + 1] and keys[lo] == key else -1
            row = last_row[lev]
            if row < 0:
                continue
            for k in range(first[row], first[row + 1]):
                p = tri_ids[k]
                off = _dot(unit_normal[p, 0], unit_normal[p, 1], unit_normal[p, 2], m0, m1, m2) - plane[p]
                if not abs(off) <= reach:
                    continue
                a0, a1, a2 = tri[p, 0, 0], tri[p, 0, 1], tri[p, 0, 2]
                e10, e11, e12 = tri[p, 1, 0] - a0, tri[p, 1, 1] - a1, tri[p, 1, 2] - a2
                e20, e21, e22 = tri[p, 2, 0] - a0, tri[p, 2, 1] - a1, tri[p, 2, 2] - a2
                p0, p1, p2 = d1 * e22 - d2 * e21, d2 * e20 - d0 * e22, d0 * e21 - d1 * e20
                det = _dot(p0, p1, p2, e10, e11, e12)
                if det == 0:
                    continue
                inv = 1.0 / det
                s0, s1, s2 = o0 - a0, o1 - a1, o2 - a2
                u = _dot(s0, s1, s2, p0, p1, p2) * inv
                if not (u >= 0 and u <= 1):  # most candidates leave here (u <= 1 is implied by the test below)
                    continue
                q0, q1, q2 = s1 * e12 - s2 * e11, s2 * e10 - s0 * e12, s0 * e11 - s1 * e10
                v = _dot(d0, d1, d2, q0, q1, q2) * inv
                t = _dot(e20, e21, e22, q0, q1, q2) * inv
                if u >= 0 and v >= 0 and u + v <= 1 and t >= t_lo[i] and t <= t_hi[i]:
                    if n == cap:
                        cap *= 2
                        ray, prim, hit_t = _grown(ray, cap), _grown(prim, cap), _grown(hit_t, cap)
                    ray[n], prim[n], hit_t[n] = i, p, t
                    n += 1
    return ray[:n], prim[:n], hit_t[:n]


@njit(cache=True, nogil=True)
def window_halves(dirs, t_lo, t_hi):
    """Each window's half length along its ray (only the plane test's reach and the grid's margin read it,
    both with slack: its rounding is free)."""
    out = np.empty(len(dirs))
    for i in range(len(dirs)):
        out[i] = 0.5 * (t_hi[i] - t_lo[i]) * np.sqrt(dirs[i, 0] * dirs[i, 0] + dirs[i, 1] * dirs[i, 1] + dirs[i, 2] * dirs[i, 2])
    return out


@njit(inline="always")
def _grown(a, cap):
    out = np.empty(cap, a.dtype)
    out[: len(a)] = a
    return out


@njit(cache=True, nogil=True)
def cells_near(a, count, tri, normal, cell, r, offset):
    """The grid cells each triangle goes into: of the cells of its box (`a`: first cell, `count` cells per
    axis, x fastest), those whose centre is within r of its plane (`normal`: unit) and within r outside each
    of its edges. Conservative by construction: r is the cell's half diagonal plus the grid's margin, far
    more than any rounding, so this arithmetic need not be numpy's to the bit (the cells only choose
    candidates; the crossings are tested exactly). Returns (triangle, cell key) in that order: a cell's key
    packs its indices shifted by `offset` into 21 bits each, x highest (as window_crossings looks them up)."""
    total = 0
    for i in range(len(a)):
        total += count[i, 0] * count[i, 1] * count[i, 2]
    owner, key = np.empty(total, np.int64), np.empty(total, np.int64)
    out = np.empty((3, 3))  # the unit in-plane normals of the edges (vertex e to e+1), pointing out
    n = 0
    for i in range(len(a)):
        n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
        for e in range(3):
            v, w, other = tri[i, e], tri[i, (e + 1) % 3], tri[i, (e + 2) % 3]
            g0, g1, g2 = w[0] - v[0], w[1] - v[1], w[2] - v[2]
            o0, o1, o2 = g1 * n2 - g2 * n1, g2 * n0 - g0 * n2, g0 * n1 - g1 * n0
            side = _dot(o0, o1, o2, v[0] - other[0], v[1] - other[1], v[2] - other[2])
            sign = 1.0 if side > 0 else -1.0 if side < 0 else 0.0 if side == 0 else np.nan  # numpy's sign
            o0, o1, o2 = o0 * sign, o1 * sign, o2 * sign
            length = max(np.sqrt(o0 * o0 + o1 * o1 + o2 * o2), 1e-300)
            out[e, 0], out[e, 1], out[e, 2] = o0 / length, o1 / length, o2 / length
        for cz in range(count[i, 2]):
            for cy in range(count[i, 1]):
                for cx in range(count[i, 0]):
                    c0, c1, c2 = a[i, 0] + cx, a[i, 1] + cy, a[i, 2] + cz
                    p0, p1, p2 = (c0 + 0.5) * cell, (c1 + 0.5) * cell, (c2 + 0.5) * cell
                    v = tri[i, 0]
                    if not abs(_dot(n0, n1, n2, p0 - v[0], p1 - v[1], p2 - v[2])) <= r:
                        continue
                    inside = True
                    for e in range(3):
                        v = tri[i, e]
                        if not _dot(out[e, 0], out[e, 1], out[e, 2], p0 - v[0], p1 - v[1], p2 - v[2]) <= r:
                            inside = False
                            break
                    if inside:
                        owner[n] = i
                        key[n] = ((c0 + offset) << 42) | ((c1 + offset) << 21) | (c2 + offset)
                        n += 1
    return owner[:n], key[:n]


@njit(cache=True, nogil=True)
def remember(seen_prim, seen_t, prim, t, keep):
    """In place: the rays still walking (`keep`) moved to the front rows, each with its newest crossing (prim,
    t) put first among the faces it remembers (the oldest forgotten). Returns how many rows are kept (fresh
    arrays each step cost more in page faults than the copying)."""
    m = 0
    for r in range(len(keep)):
        if keep[r]:
            for k in range(seen_prim.shape[1] - 1, 0, -1):  # backwards: row m may be row r itself
                seen_prim[m, k], seen_t[m, k] = seen_prim[r, k - 1], seen_t[r, k - 1]
            seen_prim[m, 0], seen_t[m, 0] = prim[r], t[r]
            m += 1
    return m


@njit(cache=True, nogil=True)
def nearest_fresh(n_rays, ray, prim, t, owner, seen_prim, seen_t, same):
    """Per ray, the nearest of its crossings (ray, prim, t) not crossed before: a face is crossed before if it
    is in the ray's `seen_prim`, or is of the same object as a seen face at the same distance (within
    same[ray]: the neighbour across a shared edge). Exact ties go to the lower object, then the lower
    triangle. Returns the primitive per ray, -1 where none is left."""
    best = np.full(n_rays, -1, np.int64)
    best_t = np.empty(n_rays, np.float64)
    for k in range(len(ray)):
        r, p, tk = ray[k], prim[k], t[k]
        repeat = False
        for j in range(seen_prim.shape[1]):
            s = seen_prim[r, j]
            if s == p or (s >= 0 and owner[s] == owner[p] and abs(seen_t[r, j] - tk) <= same[r]):
                repeat = True
                break
        if repeat:
            continue
        b = best[r]
        if b < 0 or tk < best_t[r] or (tk == best_t[r] and (owner[p] < owner[b] or (owner[p] == owner[b] and p < b))):
            best[r], best_t[r] = p, tk
    return best


@njit(cache=True, nogil=True)
def points_at(origins, dirs, t, rows):
    """origins[rows] + t[rows, None] * dirs[rows], without numpy's gathered temporaries."""
    out = np.empty((len(rows), 3))
    for j in range(len(rows)):
        i = rows[j]
        for k in range(3):
            out[j, k] = origins[i, k] + t[i] * dirs[i, k]
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def plane_t(prim, normal, v0, origins, dirs):
    """Float64 distance along dirs[i] from origins[i] to the plane of triangle prim[i] (inf where prim < 0)."""
    t = np.full(len(prim), np.inf)
    for i in range(len(prim)):
        p = prim[i]
        if p >= 0:
            n0, n1, n2 = normal[p, 0], normal[p, 1], normal[p, 2]
            num = _dot(n0, n1, n2, v0[p, 0] - origins[i, 0], v0[p, 1] - origins[i, 1], v0[p, 2] - origins[i, 2])
            t[i] = num / _dot(n0, n1, n2, dirs[i, 0], dirs[i, 1], dirs[i, 2])
    return t
