"""Supports and rigs in a user's world (the `blend` layout): found from its triangles alone.

Supports are upward faces (within 10 degrees of +z) at a height in `world.support_height`, joined where they
share vertices into surfaces of at least `world.support_area`, with `world.clearance` free above. An object
stands on one only where every point of its footprint rests on it (rays down from just above meet that
surface) and its box meets none of the world's triangles. A rig stands at the support as in the room preset
(table-side framing), in free space: no mesh within 10 cm, nothing between it and the objects, not inside a
closed mesh (no ray from it meets a back face first), not over the support, and inside the room when the
objects' place is closed (most rays from it meet the world).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.scenes.description.scene import StereoRig, look_at, to_matrix
from clearstereo.scenes.samplers import objects as fam
from clearstereo.scenes.samplers.placement import Resting, eye_beside, rig_rand
from clearstereo.scenes.worlds.blendfile import BlendWorld

UP_COS = np.cos(np.deg2rad(10.0))
HEIGHT_BIN = 0.005  # metres: upward faces this close in height are one surface (if they touch)
REST_TOL = 0.002  # metres: a footprint point rests on the support if the surface is this close to its top
EYE_CLEARANCE = 0.1
MIN_ROOM = 0.06  # metres: the cluster's centre has a disc this large of its support around it
ENCLOSED = 0.7  # share of probe directions from the rig that must meet the room (a window or door lets a few out)
_PROBE_DIRS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [1, 1, 1], [-1, -1, 1], [1, -1, -1], [-1, 1, -1]],
    dtype=np.float64,
)
_PROBE_DIRS /= np.linalg.norm(_PROBE_DIRS, axis=1, keepdims=True)


def disc_points(xy: np.ndarray, radius: float) -> np.ndarray:
    """A disc's centre and 12 points on its rim: the footprint tested against a support."""
    ring = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    return np.vstack([xy, xy + radius * np.column_stack([np.cos(ring), np.sin(ring)])])


@dataclass
class GeoSupport:
    """An upward surface of the world: its height, triangles (n, 3, 3), area and xy bounds."""

    top: float
    tri: np.ndarray
    area: float
    lo: np.ndarray
    hi: np.ndarray

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """An area-weighted random point (x, y) on it."""
        a = np.linalg.norm(np.cross(self.tri[:, 1] - self.tri[:, 0], self.tri[:, 2] - self.tri[:, 0]), axis=1)
        k = int(rng.choice(len(a), p=a / a.sum()))
        r1, r2 = rng.random(2)
        s = np.sqrt(r1)
        p = (1 - s) * self.tri[k, 0] + s * (1 - r2) * self.tri[k, 1] + s * r2 * self.tri[k, 2]
        return p[:2]


class WorldGeometry:
    """The world's triangles for placement: first hits (Embree, float32: placement needs no more) and the
    triangles' boxes and normals."""

    def __init__(self, world: BlendWorld):
        from clearstereo.scenes.geometry.embree import Triangles

        tri = np.concatenate([m.triangles for m in world.groups.values()])
        self.tri = tri
        self._scene = Triangles(tri)
        self.box_lo, self.box_hi = tri.min(1), tri.max(1)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.unit_normal = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        self.near_lo, self.near_hi = self.box_lo, self.box_hi
        self.supports: dict[tuple, list] = {}  # find_supports' answers by its settings

    def intersect(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(t, triangle index or -1) of each ray's first hit (origins: one per ray, or one for all); t is inf
        where nothing is hit."""
        prim, t = self._scene.first_hits(origins, dirs)
        t = np.where(prim >= 0, t.astype(np.float64), np.inf)
        return t, prim

    def rests(self, xy: np.ndarray, top: float) -> np.ndarray:
        """Whether each point (x, y) has the surface at height `top` right under it (an upward face)."""
        h = 0.01
        o = np.column_stack([xy, np.full(len(xy), top + h)])
        d = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
        t, prim = self.intersect(o, d)
        up = self.unit_normal[np.maximum(prim, 0), 2] > UP_COS
        return (prim >= 0) & up & (np.abs(t - h) <= REST_TOL)

    def focus(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Keep for `box_free` only the triangles whose boxes meet the region (lo, hi), where objects can stand."""
        near = (self.box_lo <= hi).all(1) & (self.box_hi >= lo).all(1)
        self.near_lo, self.near_hi = self.box_lo[near], self.box_hi[near]

    def box_free(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """No world triangle's box meets the box (lo, hi) (conservative: boxes, not triangles)."""
        hit = (self.near_lo <= hi).all(1) & (self.near_hi >= lo).all(1)
        return not hit.any()

    def first_hit(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.intersect(np.reshape(origin, (1, 3)), dirs)  # one origin for all the rays


_GEOMETRY: dict[str, WorldGeometry] = {}  # by file content: built once per process (a worker renders many samples)


def world_geometry(world: BlendWorld) -> WorldGeometry:
    if world.sha256 not in _GEOMETRY:
        _GEOMETRY.clear()
        _GEOMETRY[world.sha256] = WorldGeometry(world)
    return _GEOMETRY[world.sha256]


def find_supports(geo: WorldGeometry, height: tuple[float, float], min_area: float, clearance: float) -> list[GeoSupport]:
    """The world's support surfaces, largest first (worked out once per geometry and settings)."""
    key = (tuple(height), min_area, clearance)
    if key not in geo.supports:
        geo.supports[key] = _find_supports(geo, height, min_area, clearance)
        if geo.supports[key]:  # objects stand on them: up to a metre above, a little beyond their edges
            lo = np.min([[*s.lo, s.top] for s in geo.supports[key]], axis=0) - [0.5, 0.5, 0.01]
            hi = np.max([[*s.hi, s.top] for s in geo.supports[key]], axis=0) + [0.5, 0.5, 1.0]
            geo.focus(lo, hi)
    return geo.supports[key]


def _find_supports(geo: WorldGeometry, height: tuple[float, float], min_area: float, clearance: float) -> list[GeoSupport]:
    tri = geo.tri
    up = geo.unit_normal[:, 2] > UP_COS
    z = tri[:, :, 2].mean(1)
    idx = np.nonzero(up & (z >= height[0]) & (z <= height[1]))[0]
    if not len(idx):
        return []
    # free space above each candidate face's centre
    c = tri[idx].mean(1)
    t, _ = geo.intersect(c + [0.0, 0.0, 1e-4], np.tile([0.0, 0.0, 1.0], (len(idx), 1)))
    idx = idx[t >= clearance]
    if not len(idx):
        return []
    # faces that share a vertex (rounded to 0.1 mm) and a height bin are one surface: union-find over vertices
    key = np.round(tri[idx] / 1e-4).astype(np.int64).reshape(-1, 3)
    _, vid = np.unique(key, axis=0, return_inverse=True)
    vid = vid.reshape(-1, 3)
    hbin = np.round(z[idx] / HEIGHT_BIN).astype(np.int64)
    parent = np.arange(len(idx))
    first: dict[tuple[int, int], int] = {}

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for f in range(len(idx)):
        for v in vid[f]:
            k = (int(v), int(hbin[f]))
            g = first.setdefault(k, f)
            if g != f:
                ra, rb = root(f), root(g)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(f) for f in range(len(idx))])
    out = []
    for r in np.unique(roots):
        t3 = tri[idx[roots == r]]
        area = float(0.5 * np.linalg.norm(np.cross(t3[:, 1] - t3[:, 0], t3[:, 2] - t3[:, 0]), axis=1).sum())
        if area >= min_area:
            top = float(t3[:, :, 2].max())
            out.append(GeoSupport(top, t3, area, t3[:, :, :2].reshape(-1, 2).min(0), t3[:, :, :2].reshape(-1, 2).max(0)))
    return sorted(out, key=lambda s: -s.area)


def _enclosed(geo: WorldGeometry, point: np.ndarray) -> bool:
    _, prim = geo.first_hit(point, _PROBE_DIRS)
    return bool((prim >= 0).sum() >= ENCLOSED * len(prim))


def _clear_eye(geo: WorldGeometry, eye: np.ndarray, target: np.ndarray, top: float) -> bool:
    t, prim = geo.first_hit(eye, _PROBE_DIRS)
    if (t < EYE_CLEARANCE).any():
        return False
    if _enclosed(geo, target) and (prim >= 0).sum() < ENCLOSED * len(prim):
        return False  # the objects stand in a room, the rig would not (most directions open to the sky)
    hit = prim >= 0
    if (np.einsum("ij,ij->i", geo.unit_normal[prim[hit]], _PROBE_DIRS[hit]) > 0).any():
        return False  # a back face seen first: inside a closed mesh, or behind a wall
    to = target - eye
    dist = float(np.linalg.norm(to))
    t, _ = geo.first_hit(eye, (to / dist)[None])
    if t[0] < dist - 0.05:
        return False
    t, _ = geo.first_hit(eye, np.array([[0.0, 0.0, -1.0]]))
    return bool(t[0] > eye[2] - top + 0.05)  # standing beside the support, not over it


def table_side_rig(rng, cfg, geo: WorldGeometry, sup: GeoSupport, centre: np.ndarray, radius: float) -> StereoRig | None:
    """A rig beside `sup` framing the disc (centre, radius) on it, from any side with a clear view (60 tries)."""
    for _ in range(60):
        eye, target = eye_beside(rng, cfg, centre, radius, sup.top, lambda r: r.uniform(0, 2 * np.pi))
        if not _clear_eye(geo, eye, target, sup.top):
            continue

        pose = np.asarray(look_at(eye, target))
        roll = np.deg2rad(rng.uniform(*cfg.camera.roll_deg))
        c, s = np.cos(roll), np.sin(roll)
        pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        return rig_rand(rng, cfg, to_matrix(pose))
    return None


def support_proposer(cfg, geo: WorldGeometry, supports: list[GeoSupport], sup: GeoSupport | None, disc=None, view: StereoRig | None = None):
    """Proposals resting on a support: `sup` (inside `disc` (centre, radius) if given), or where a random ray of
    the left camera `view` meets any support."""

    def propose(rng, family, shape, vertices):
        obj = Resting.draw(rng, cfg, vertices)
        radius = obj.radius
        on = sup
        if view is not None:
            m = 0.06
            pose = np.asarray(view.pose, dtype=np.float64)
            x, y = rng.uniform(m, 1 - m) * view.width, rng.uniform(m, 1 - m) * view.height
            d = pose[:3, :3] @ np.array([(x - view.cx) / view.fx, (y - view.cy) / view.fy, 1.0])
            t, prim = geo.first_hit(pose[:3, 3], d[None])
            if prim[0] < 0 or geo.unit_normal[prim[0], 2] <= UP_COS:
                return None
            p = pose[:3, 3] + t[0] * d
            on = next((q for q in supports if abs(p[2] - q.top) <= REST_TOL and (q.lo <= p[:2]).all() and (p[:2] <= q.hi).all()), None)
            if on is None:
                return None
            xy = p[:2]
        elif disc is not None:
            r, a = disc[1] * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi)
            xy = disc[0] + r * np.array([np.cos(a), np.sin(a)])
        else:
            xy = on.sample(rng)
        if not geo.rests(disc_points(xy, radius + 0.005), on.top).all():
            return None
        box_lo = np.array([xy[0] - radius, xy[1] - radius, on.top + fam.TABLE_GAP / 2])
        box_hi = np.array([xy[0] + radius, xy[1] + radius, on.top + fam.TABLE_GAP + (obj.hi - obj.lo)[2] + 0.003])
        if not geo.box_free(box_lo, box_hi):
            return None
        return obj.at(xy, on.top)

    return propose
