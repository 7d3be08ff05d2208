"""The reference walk along pixel rays: every triangle of the scene tested in float64 (Moller-Trumbore, edges
included), all hits sorted, hits of one object at one distance merged (a ray through a shared edge), up to and
including the first opaque surface. Independent of Embree and of the grid the ground truth uses."""

import numpy as np

from clearstereo.scenes.description.scene import Scene

SAME = 1e-9  # relative distance under which two hits of one object are one crossing


def all_hits(tris: np.ndarray, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(rays, triangles) float64 hit distances, inf where a ray misses a triangle."""
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    p = np.cross(d[:, None, :], e2[None])
    det = np.einsum("rtk,tk->rt", p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o[:, None, :] - v0[None]
        u = np.einsum("rtk,rtk->rt", s, p) * inv
        q = np.cross(s, e1[None])
        v = np.einsum("rk,rtk->rt", d, q) * inv
        t = np.einsum("tk,rtk->rt", e2, q) * inv
    ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.where(ok, t, np.inf)


def brute_force_layers(scene: Scene, meshes=None, view: str = "left", chunk: int = 64) -> list[list[tuple[float, int]]]:
    """Per pixel (row-major): [(planar depth, object index), ...] nearest first, through transparent objects up to
    and including the first opaque one."""
    meshes = scene.world_meshes() if meshes is None else meshes
    tris = np.concatenate([m.triangles for m in meshes])
    owner = np.repeat(np.arange(len(meshes)), [len(m.faces) for m in meshes])
    transparent = [scene.materials[ob.material].transparent for ob in scene.objects]
    o, d = scene.rig.pixel_rays(view)
    out = []
    for k in range(0, len(o), chunk):
        t = all_hits(tris, o[k : k + chunk], d[k : k + chunk])
        for row in t:
            hit = np.nonzero(np.isfinite(row))[0]
            order = hit[np.lexsort((hit, owner[hit], row[hit]))]
            walk: list[tuple[float, int]] = []
            for tri in order:
                tt, ob = float(row[tri]), int(owner[tri])
                if any(ob == b and abs(tt - a) <= SAME * max(tt, 1.0) for a, b in walk):
                    continue
                walk.append((tt, ob))
                if not transparent[ob]:
                    break
            out.append(walk)
    return out


def compare_layers(gt, ref, rig, tol_px: float = 1e-4, transparent=None) -> None:
    """Every pixel's layers (count, objects, disparities within tol_px) and behind label equal the reference.
    With `transparent` (per object), a walk whose last hit is transparent left the scene: no behind label."""
    fb = rig.fx * rig.baseline
    n_layers = (gt.layers_disp > 0).sum(0).ravel()
    disp = gt.layers_disp.reshape(len(gt.layers_disp), -1)
    inst = gt.layers_instance.reshape(len(gt.layers_instance), -1)
    behind = gt.disp_left_behind.ravel()
    for px, walk in enumerate(ref):
        assert n_layers[px] == len(walk), (px, walk, disp[:, px], inst[:, px])
        if not walk:
            continue
        want = np.array([fb / t for t, _ in walk])
        assert np.abs(disp[: len(walk), px] - want).max() <= tol_px, (px, walk, disp[:, px])
        assert list(inst[: len(walk), px]) == [b + 1 for _, b in walk], (px, walk, inst[:, px])
        if transparent is not None and transparent[walk[-1][1]]:
            assert behind[px] == 0, (px, walk, behind[px])
        else:
            assert behind[px] == disp[len(walk) - 1, px]
