"""What the layouts (tabletop, flying, room, a .blend world) share to fill a scene: one object of a family,
its extent, an object resting on a support, rejection-sampled placement without overlap, the stereo rig at a
pose and a rig standing beside a table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.description.scene import StereoRig, trs
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers import objects as fam


def pick(rng: np.random.Generator, weights: dict[str, float], where: str) -> str:
    names = [k for k, w in weights.items() if w > 0]
    if not names:
        raise ValueError(f"{where}: no entry with a positive weight")
    p = np.array([weights[k] for k in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def bounds(vertices: np.ndarray, rotation: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    v = vertices @ (rotation * scale).T
    return v.min(0), v.max(0)


@dataclass
class Resting:
    """An object drawn to rest on a support: its scale and turn (cfg.objects.scale, a yaw; laid on its side
    with probability `lying`), its box so turned, and the radius of its footprint."""

    scale: float
    rotation: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    radius: float

    @staticmethod
    def draw(rng: np.random.Generator, cfg: SceneConfig, vertices: np.ndarray, lying: float = 0.0) -> Resting:
        s = float(rng.uniform(*cfg.objects.scale))
        rot = fam.yaw(rng.uniform(0, 2 * np.pi))
        if lying > 0 and rng.random() < lying:
            rot = rot @ fam.lying_flat()
        lo, hi = bounds(vertices, rot, s)
        return Resting(s, rot, lo, hi, float(np.linalg.norm((hi - lo)[:2]) / 2))

    def at(self, xy: np.ndarray, top: float) -> tuple[np.ndarray, float, np.ndarray]:
        """The proposal (for `place_objects`) standing at xy on a support whose top is at z = top: resting
        objects.TABLE_GAP above it (a bottom coplanar with the support would z-fight, in the renderer and in
        the behind-the-glass labels)."""
        offset = -(self.lo + self.hi) / 2
        pos = np.array([xy[0] + offset[0], xy[1] + offset[1], top - self.lo[2] + fam.TABLE_GAP])
        return np.array([xy[0], xy[1], top]), self.radius, np.asarray(trs(pos, self.rotation, self.scale))


def eye_beside(
    rng: np.random.Generator, cfg: SceneConfig, centre: np.ndarray, radius: float, top: float, azimuth
) -> tuple[np.ndarray, np.ndarray]:
    """One draw of a rig standing beside a table, as Booster's stood: the disc (centre, radius) on its top fills
    camera.fill of the image width from camera.distance, camera.height above the top, pitched down by
    camera.pitch_deg, from the direction `azimuth(rng)` (radians). Returns (eye, target: the objects' mid height)."""
    cam = cfg.camera
    target = np.array([*centre, top + 0.06])
    tan_half = np.tan(np.deg2rad(np.mean(cam.hfov_deg)) / 2)
    dist = float(np.clip(radius / (rng.uniform(*cam.fill) * tan_half), *cam.distance))
    pitch = np.deg2rad(rng.uniform(*cam.pitch_deg))
    rise = float(np.clip(0.06 + dist * np.tan(pitch), *cam.height))
    az = azimuth(rng)
    return np.array([*(centre + dist * np.array([np.cos(az), np.sin(az)])), top + rise]), target


def rig_rand(rng: np.random.Generator, cfg: SceneConfig, pose) -> StereoRig:
    hfov = np.deg2rad(rng.uniform(*cfg.camera.hfov_deg))
    f = cfg.width / (2 * np.tan(hfov / 2))
    return StereoRig(
        width=cfg.width,
        height=cfg.height,
        fx=float(f),
        fy=float(f),
        cx=cfg.width / 2,
        cy=cfg.height / 2,
        baseline=float(rng.uniform(*cfg.camera.baseline)),
        pose=pose,
    )


def object_rand(rng: np.random.Generator, family: str, cfg: SceneConfig) -> tuple[str, list]:
    """(kind, parts) of one object of a registered family (`scenes.description.families`): compound families give several parts."""
    if family not in FAMILIES:
        raise ValueError(f"objects.families: unknown family {family!r} (known: {', '.join(FAMILIES)})")
    return FAMILIES[family].draw(rng, cfg)


def part_rotation(part) -> np.ndarray | None:
    return None if part.rotation is None else np.asarray(part.rotation, dtype=np.float64)


def parts_vertices(parts) -> np.ndarray:
    """Every vertex of a compound object in its own frame (each part rotated, then offset)."""
    out = []
    for p in parts:
        v = build_mesh(p.shape.kind, p.shape.params).vertices
        r = part_rotation(p)
        out.append((v if r is None else v @ r.T) + np.asarray(p.offset))
    return np.concatenate(out)


def place_objects(
    rng_obj,
    cfg: SceneConfig,
    b,
    propose,
    count: tuple[int, int] | None = None,
    prefix: str = "",
    families: dict[str, float] | None = None,
    placed: list | None = None,
) -> list:
    """Rejection-sample non-overlapping bounding spheres; `propose(rng, family, shape, vertices)` ->
    (centre, radius, transform) or None. Families by `families` (default objects.families), clear of the
    objects already `placed` (extended in place). Returns the (centre, radius) of every placed object."""
    placed = [] if placed is None else placed
    first = len(placed)  # object names go on numbering after those
    lo, hi = count or cfg.objects.count
    n = int(rng_obj.integers(lo, hi + 1))
    for k in range(first, first + n):
        family = pick(rng_obj, families or cfg.objects.families, "objects.families")
        kind, parts = object_rand(rng_obj, family, cfg)
        vertices = parts_vertices(parts)  # once per object, not per placement attempt
        for _attempt in range(40):
            proposal = propose(rng_obj, family, parts[0].shape, vertices)
            if proposal is None:
                continue
            centre, radius, transform = proposal
            if all(np.linalg.norm(centre - c) > radius + r + 0.005 for c, r in placed):
                placed.append((centre, radius))
                p0 = parts[0]
                if len(parts) == 1 and p0.offset == (0.0, 0.0, 0.0) and (p0.template, p0.aspect, p0.rotation, p0.material) == (None,) * 4:
                    # recorded as its part (an empty container is glassware)
                    b.add(f"{prefix}{family}{k}_{kind}", parts[0].family, parts[0].shape, transform, role=parts[0].role)
                else:
                    b.add_parts(f"{prefix}{family}{k}_{kind}", parts, transform)
                if FAMILIES[family].record is not None:
                    section, describe = FAMILIES[family].record
                    if kind not in b.info.get(section, {}):
                        b.info.setdefault(section, {})[kind] = describe(parts)
                break
    return placed
