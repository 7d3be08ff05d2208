"""Lofts: surfaces swept like `revolve` but round a cross-section that need not be a circle. Square, oval and flat
bottles, faceted tumblers, fluted and twisted walls, spouts, and relief cut into a wall (dimples, knurling, cut
crystal, pressed rings) are all one surface here: a profile of (r, z) points as `revolve` takes it, each point
becoming a ring

    P(theta, z) = (r rho(theta, z) + w relief(theta, z)) (cos(theta + twist z), sin(theta + twist z), z)

with rho the section's radial function (star-shaped: one hit per ray from the axis, so a ring never crosses
itself, and scaled copies of a ring nest) and relief a displacement in metres applied where the point's weight
w (`relief_mask`) is 1: a wall's outside, never its inside. A vessel's walls, its liquid and the liquid's free
surface are profiles of one object lofted round the same section with the same theta grid, so the rings where
they meet (the fill line) are the same floats, as `revolve` gives them.

Deterministic like every generator (no randomness: samplers draw the parameters), outward winding, smooth
normals from the faces (hard edges where the profile repeats a point, as `revolve`), flat for sharp polygons.
"""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.geometry.mesh import TriangleMesh, check_profile, drop_degenerate, grid_faces

SECTION_SHAPES = ("circle", "superellipse", "polygon", "heart")
RELIEF_KINDS = ("dimples", "knurl", "facets", "flutes", "rings")
_DENSE = 4096  # samples of a section when its theta grid is chosen


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _check_section(section: dict) -> dict:
    s = dict(section or {"shape": "circle"})
    known = {"shape", "aspect", "exponent", "sides", "corner", "ribs", "rib_depth", "round_from", "spout"}
    bad = sorted(set(s) - known)
    if bad:
        raise ValueError(f"section.{bad[0]}: unknown field (expected: {', '.join(sorted(known))})")
    shape = s.get("shape", "circle")
    if shape not in SECTION_SHAPES:
        raise ValueError(f"section.shape: expected one of {', '.join(SECTION_SHAPES)}, got {shape!r}")
    if not 0.1 <= float(s.get("aspect", 1.0)) <= 1.0:
        raise ValueError(f"section.aspect: expected 0.1..1 (depth over width), got {s.get('aspect')}")
    if shape == "superellipse" and not 1.5 <= float(s.get("exponent", 4.0)) <= 40:
        raise ValueError(f"section.exponent: expected 1.5..40, got {s.get('exponent')}")
    if shape == "polygon":
        if int(s.get("sides", 6)) < 3:
            raise ValueError(f"section.sides: expected >= 3, got {s.get('sides')}")
        if not 0.0 <= float(s.get("corner", 0.1)) < 1.0:
            raise ValueError(f"section.corner: expected 0 <= corner < 1 (rounding over the inradius), got {s.get('corner')}")
    if int(s.get("ribs", 0)) < 0 or not 0.0 <= float(s.get("rib_depth", 0.0)) < 0.3:
        raise ValueError("section.ribs/rib_depth: expected a count >= 0 and a depth 0..0.3 of the radius")
    if "round_from" in s and (len(s["round_from"]) != 2 or not s["round_from"][0] < s["round_from"][1]):
        raise ValueError(f"section.round_from: expected [z0, z1] with z0 < z1, got {s['round_from']}")
    spout = s.get("spout")
    if spout is not None and (set(spout) != {"size", "width", "z"} or not 0 < spout["size"] < 0.6 or not 0 < spout["width"] < 1.5):
        raise ValueError(f"section.spout: expected {{size: 0..0.6, width: 0..1.5 rad, z: [z0, z1]}}, got {spout}")
    return s


def _base_rho(s: dict, theta: np.ndarray) -> np.ndarray:
    """The section's shape at unit size (x half-width 1 before ribs), squashed along y to depth `aspect`: the
    unit shape's boundary along the direction (cos, sin / aspect), over that direction's length."""
    shape, aspect = s.get("shape", "circle"), float(s.get("aspect", 1.0))
    c, sn = np.cos(theta), np.sin(theta) / aspect
    length = np.hypot(c, sn)
    phi = np.arctan2(sn, c)
    if shape == "circle":
        rho = np.ones_like(phi)
    elif shape == "superellipse":
        n = float(s.get("exponent", 4.0))
        rho = (np.abs(np.cos(phi)) ** n + np.abs(np.sin(phi)) ** n) ** (-1.0 / n)
    elif shape == "polygon":
        rho = polygon_rho(phi, int(s.get("sides", 6)), float(s.get("corner", 0.1)))
    else:
        rho = heart_rho(phi)
    rho = rho / length
    ribs, depth = int(s.get("ribs", 0)), float(s.get("rib_depth", 0.0))
    if ribs and depth:  # moulded ribs round the section: both faces of a wall follow them
        rho = rho * (1.0 - depth * 0.5 * (1.0 - np.cos(ribs * theta)))
    return rho


def polygon_rho(theta: np.ndarray, sides: int, corner: float) -> np.ndarray:
    """Radial function of a regular polygon of inradius 1, a facet's normal along theta = 0, its corners
    rounded by circles of radius `corner` (0: sharp): the distance from the centre to the boundary along theta."""
    step = 2 * np.pi / sides
    alpha = (theta + step / 2) % step - step / 2  # angle from the nearest facet's normal
    flat = 1.0 / np.cos(alpha)
    if corner <= 0:
        return flat
    half = np.pi / sides
    on_flat = np.abs(np.tan(alpha)) <= (1.0 - corner) * np.tan(half)
    vx, vy = 1.0 - corner, (1.0 - corner) * np.tan(half)  # the corner circle's centre, in the facet's frame
    dv = np.cos(alpha) * vx + np.abs(np.sin(alpha)) * vy
    arc = dv + np.sqrt(np.maximum(dv * dv - (vx * vx + vy * vy) + corner * corner, 0.0))
    return np.where(on_flat, flat, arc)


def _heart_table() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2 * np.pi, _DENSE, endpoint=False)
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t) + 2.0  # lobes up, about its middle
    ang = np.arctan2(y, x) % (2 * np.pi)
    order = np.argsort(ang)
    ang, r = ang[order], np.hypot(x, y)[order]
    return np.concatenate([ang - 2 * np.pi, ang, ang + 2 * np.pi]), np.tile(r / r.max(), 3)


_HEART = _heart_table()


def heart_rho(theta: np.ndarray) -> np.ndarray:
    """A heart (the classic sine curve, star-shaped about a point 2 units above its centre): lobes towards +y,
    its point towards -y, at most 1."""
    return np.interp(np.asarray(theta) % (2 * np.pi), *_HEART)


def section_rho(section: dict, theta, z) -> np.ndarray:
    """rho(theta, z): the base shape, going round towards a circle over `round_from` (a square bottle's round
    neck), times a spout pulled out of the rim (`spout`: size, angular width, the z range it grows over)."""
    s = _check_section(section)
    theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
    rho = _base_rho(s, theta)
    if "round_from" in s:
        z0, z1 = map(float, s["round_from"])
        b = _smoothstep((z - z0) / (z1 - z0))
        rho = rho + b * (section_extent(s)[0] - rho)  # towards the inscribed circle: a neck a cap fits
    spout = s.get("spout")
    if spout is not None:
        z0, z1 = map(float, spout["z"])
        d = np.angle(np.exp(1j * theta))  # the spout points along +x
        rho = rho * (1.0 + float(spout["size"]) * np.exp(-((d / float(spout["width"])) ** 2)) * _smoothstep((z - z0) / (z1 - z0)) ** 2)
    return rho


def section_extent(section: dict) -> tuple[float, float]:
    """(min, max) of the base section's rho: its inscribed and circumscribed radii at unit size."""
    s = _check_section(section)
    rho = _base_rho(s, np.linspace(0.0, 2 * np.pi, _DENSE, endpoint=False))
    return float(rho.min()), float(rho.max())


def relief_offset(relief: list[dict], theta, z, radius) -> np.ndarray:
    """The displacement (metres, <= 0: cut into the wall) of each relief band at (theta, z) on a wall of
    `radius`: dimples (a beer mug's), knurling (small pyramids), cut-crystal facets (diamonds), vertical flutes,
    horizontal pressed rings. Each band fades in and out over `fade` metres at its ends."""
    theta, z, radius = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float), np.asarray(radius, float))
    out = np.zeros(theta.shape)
    for k, band in enumerate(relief or ()):
        kind = band.get("kind")
        if kind not in RELIEF_KINDS:
            raise ValueError(f"relief[{k}].kind: expected one of {', '.join(RELIEF_KINDS)}, got {kind!r}")
        z0, z1 = map(float, band["band"])
        depth, fade = float(band["depth"]), float(band.get("fade", 0.002))
        if not (z0 < z1 and depth > 0 and fade > 0):
            raise ValueError(f"relief[{k}]: expected band [z0 < z1], depth > 0 and fade > 0")
        inside = _smoothstep((z - z0) / fade) * _smoothstep((z1 - z) / fade)
        cols = int(band.get("cols", 12))
        u = theta * cols / (2 * np.pi)  # columns round the wall
        pitch = float(band.get("pitch", 2 * np.pi * float(np.mean(radius)) / cols))  # rows: square cells by default
        v = (z - z0) / pitch
        if kind == "dimples":  # rows of round hollows, every other row offset by half a column
            row = np.floor(v)
            du = (u + 0.5 * (row % 2)) % 1.0 - 0.5
            dv = v - row - 0.5
            d2 = (du * du + dv * dv) / float(band.get("size", 0.4)) ** 2
            shape = np.where(d2 < 1.0, (1.0 - d2) ** 2, 0.0)
        elif kind in ("knurl", "facets"):  # a diamond lattice of four-sided pyramids, flat-faced
            a, b = np.abs(((u + v) % 1.0) - 0.5), np.abs(((u - v) % 1.0) - 0.5)
            apex = 2.0 * np.maximum(a, b)  # 0 at a diamond's centre, 1 on the lattice's lines
            shape = apex if kind == "knurl" else 1.0 - apex  # knurling points out; cut crystal's diamonds are hollows
        elif kind == "flutes":  # vertical scallops, sharp ridges between
            shape = np.sin(np.pi * (u % 1.0))
        else:  # rings: horizontal rounded grooves (a PET bottle's, a pressed tumbler's)
            shape = np.sin(np.pi * (v % 1.0)) ** 2
        out -= depth * inside * shape
    return out


def _subdivide(profile: np.ndarray, mask: np.ndarray, step: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Profile segments longer than `step` whose two ends carry relief split evenly (relief needs rows)."""
    if step is None:
        return profile, mask
    pts, ws = [profile[:1]], [mask[:1]]
    for i in range(1, len(profile)):
        a, b = profile[i - 1], profile[i]
        n = int(np.ceil(np.linalg.norm(b - a) / step)) if mask[i - 1] > 0 and mask[i] > 0 else 1
        t = np.arange(1, n + 1)[:, None] / n
        pts.append(a + t * (b - a))
        ws.append(mask[i - 1] + t[:, 0] * (mask[i] - mask[i - 1]))
    return np.concatenate(pts), np.concatenate(ws)


def theta_grid(section: dict, segments: int) -> np.ndarray:
    """`segments` angles (increasing, from 0) spaced by arc length plus turning: a circle's are even, a rounded
    square's crowd into its corners so they shade smooth. One grid for every part of an object (the same floats)."""
    s = _check_section(section)
    if s.get("shape") == "polygon" and float(s.get("corner", 0.1)) == 0.0 and float(s.get("aspect", 1.0)) == 1.0:
        # sharp corners: a vertex on each, the rest evenly along the flat facets (exact planes)
        sides = int(s["sides"])
        if segments % sides:
            raise ValueError(f"segments: a sharp polygon of {sides} sides takes a multiple of {sides}, got {segments}")
        step, per = 2 * np.pi / sides, segments // sides
        half = np.pi / sides
        along = np.arctan(np.tan(half) * np.linspace(-1.0, 1.0, per + 1)[:-1])  # even along the facet, from a corner
        return np.sort(np.concatenate([j * step + along for j in range(sides)]) % (2 * np.pi))
    theta = np.linspace(0.0, 2 * np.pi, _DENSE + 1)
    rho = _base_rho(s, theta[:-1])
    rho = np.append(rho, rho[0])
    p = np.stack([rho * np.cos(theta), rho * np.sin(theta)], 1)
    d = np.diff(p, axis=0)
    ds = np.linalg.norm(d, axis=1)
    heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    turn = np.abs(np.diff(np.append(heading, heading[0] + 2 * np.pi)))
    weight = ds + turn * ds.sum() / (2 * np.pi)
    cum = np.concatenate([[0.0], np.cumsum(weight)])
    return np.interp(np.linspace(0.0, cum[-1], segments + 1)[:-1], cum, theta)


def loft(
    profile: list,
    section: dict | None = None,
    segments: int = 64,
    outward: str = "volume",
    relief: list[dict] | None = None,
    relief_mask: list[int] | None = None,
    twist: float = 0.0,
    max_step: float | None = None,
) -> TriangleMesh:
    """The profile's (r, z) points, each a ring round `section` (see the module's text). `relief_mask` (0/1 a
    profile point, default 0) says which points carry `relief`; `max_step` (metres) splits the profile's relief
    segments so the relief has rows; `twist` turns the section by that many radians a metre of height.
    `outward` as `revolve`'s."""
    p = check_profile(profile, segments, outward)
    mask = np.zeros(len(p)) if relief_mask is None else np.asarray(relief_mask, dtype=np.float64)
    if mask.shape != (len(p),) or not np.isin(mask, (0.0, 1.0)).all():
        raise ValueError(f"relief_mask: expected one 0 or 1 a profile point ({len(p)}), got {len(mask)}")
    if max_step is not None and max_step <= 0:
        raise ValueError("max_step: expected > 0 (metres)")
    section = _check_section(section or {"shape": "circle"})
    p, w = _subdivide(p, mask, max_step if relief else None)
    w = np.where(p[:, 0] > 0, w, 0.0)  # the axis never moves
    k = len(p)
    theta = theta_grid(section, segments)
    th = np.broadcast_to(theta[None, :], (k, segments))
    zz = np.broadcast_to(p[:, None, 1], (k, segments))
    radius = p[:, None, 0] * section_rho(section, th, zz)
    if relief:
        radius = radius + w[:, None] * relief_offset(relief, th, zz, p[:, None, 0])
    if (radius < 0).any():
        raise ValueError("relief: cuts deeper than the wall's radius")
    angle = th + twist * zz
    ring = np.stack([radius * np.cos(angle), radius * np.sin(angle), zz], -1)
    verts = np.concatenate([ring, ring[:, :1]], axis=1)  # the seam column repeats the first (same floats)
    lengths = np.linalg.norm(np.diff(p, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    u, v = np.meshgrid(np.linspace(0, 1, segments + 1), arc / max(arc[-1], 1e-300), indexing="xy")
    mesh = TriangleMesh(verts.reshape(-1, 3), grid_faces(k - 1, segments), np.stack([u, v], -1).reshape(-1, 2))
    mesh = drop_degenerate(mesh)
    t = mesh.triangles
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    if outward == "right":  # the profile's right side, carried round the section (a circle's normals, as revolve's)
        e = np.diff(p, axis=0) / np.maximum(lengths, 1e-300)[:, None]
        row = mesh.faces[:, 0] // (segments + 1)  # the profile segment each face lies on
        col = np.minimum(mesh.faces.min(1) % (segments + 1), segments - 1)
        ref = np.stack([e[row, 1] * np.cos(theta[col]), e[row, 1] * np.sin(theta[col]), -e[row, 0]], 1)
        if np.einsum("ij,ij->i", fn, ref).sum() < 0:
            mesh.faces = mesh.faces[:, ::-1].copy()
    elif mesh.signed_volume() < 0:
        mesh.faces = mesh.faces[:, ::-1].copy()
    sharp = section.get("shape") == "polygon" and float(section.get("corner", 0.1)) == 0.0
    mesh.normals = None if sharp else _vertex_normals(mesh, k, segments)
    return mesh


def _vertex_normals(mesh: TriangleMesh, rows: int, segments: int) -> np.ndarray:
    """Area-weighted face normals summed at each grid vertex, the seam's two columns as one; a repeated profile
    point is two rows whose faces lie on one side each, so the edge stays hard."""
    t = mesh.triangles
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    cols = segments + 1
    idx = mesh.faces.copy()
    r, c = idx // cols, idx % cols
    idx = r * cols + np.where(c == segments, 0, c)  # the seam column onto the first
    acc = np.zeros((rows * cols, 3))
    for j in range(3):
        np.add.at(acc, idx[:, j], fn)
    acc = acc.reshape(rows, cols, 3)
    acc[:, segments] = acc[:, 0]
    n = acc.reshape(-1, 3)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    # vertices no face uses (an axis row's copies): any unit vector, they are never shaded
    return np.where(length > 0, n / np.maximum(length, 1e-300), np.array([0.0, 0.0, 1.0]))
