"""The reference answers the ground-truth tests compare against: a float64 brute-force ray cast of every
triangle (no Embree, no grid), and the tolerance in pixels (tests of several folders import these)."""

import numpy as np

TOL_PX = 1e-4


def assert_first_surface_matches_brute_force(scene, min_hits: int = 20) -> None:
    """The left view's first-surface disparity (and which pixels hit) equals a float64 brute-force ray cast
    over every triangle of the scene."""
    from clearstereo.groundtruth import compute_ground_truth

    r = scene.rig
    o, dirs = r.pixel_rays("left")
    gt = compute_ground_truth(scene)
    tris = np.concatenate([m.triangles for m in scene.world_meshes()])
    ref = brute_force_depth(tris, o, dirs).reshape(r.height, r.width)
    hit = np.isfinite(ref)
    assert hit.sum() > min_hits and np.array_equal(hit, gt.depth_left > 0)
    assert np.abs(gt.disp_left[hit] - r.fx * r.baseline / ref[hit]).max() <= TOL_PX


def brute_force_depth(tris, origins, dirs, chunk=64):
    """Float64 Moller-Trumbore against every triangle that could be hit: the reference answer for a triangulated
    shape. Rays from one eye (a pinhole's pixels) skip the triangles whose projection's box misses the chunk's
    rays' box, a conservative cull (a triangle wholly in front of the eye is inside its vertices' projection);
    a triangle reaching behind the eye is tested against every ray."""
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    candidates = _projected_boxes(tris, origins, dirs)
    best = np.full(len(dirs), np.inf)
    for k in range(0, len(dirs), chunk):
        sel = candidates(k, k + chunk)
        if not sel.size:
            continue
        d = dirs[k : k + chunk, None, :]
        o = origins[k : k + chunk, None, :]
        a, b1, b2 = v0[sel][None], e1[sel], e2[sel]
        p = np.cross(d, b2[None])
        det = np.einsum("rtk,tk->rt", p, b1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o - a
            u = np.einsum("rtk,rtk->rt", s, p) * inv
            q = np.cross(s, b1[None])
            v = np.einsum("rtk,rtk->rt", d, q) * inv
            t = np.einsum("tk,rtk->rt", b2, q) * inv
        ok = (np.abs(det) > 1e-15) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        best[k : k + chunk] = np.where(ok, t, np.inf).min(axis=1)
    return best


def _projected_boxes(tris, origins, dirs):
    """candidates(i, j): indices of the triangles a ray i..j-1 may hit (all of them unless the rays share an eye)."""
    every = np.arange(len(tris))
    if not np.allclose(origins, origins[:1], rtol=0, atol=0):
        return lambda i, j: every
    f = dirs.mean(0) / np.linalg.norm(dirs.mean(0))
    r = np.cross(f, [0.0, 0.0, 1.0] if abs(f[2]) < 0.9 else [1.0, 0.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(f, r)
    if (dirs @ f).min() <= 1e-6:
        return lambda i, j: every
    rays = np.stack([dirs @ r, dirs @ u], -1) / (dirs @ f)[:, None]
    rel = tris - origins[0]
    z = rel @ f
    front = (z > 1e-9).all(1)
    xy = np.stack([rel @ r, rel @ u], -1) / np.where(front[:, None], z, 1.0)[..., None]
    lo, hi = xy.min(1), xy.max(1)
    margin = 1e-9 * (1 + np.abs(rays).max())

    def candidates(i, j):
        a, b = rays[i:j].min(0) - margin, rays[i:j].max(0) + margin
        hit = ~front | ((lo <= b) & (hi >= a)).all(1)
        return every[hit]

    return candidates
