"""Glass and clear plastic of every shape a kitchen holds, beside the round vessels of `vessels` and `objects`:
square, oval and flat bottles, faceted and fluted tumblers, twisted vases, dimpled beer mugs, jugs with spouts,
cut-crystal and knurled whisky and shot glasses with heavy bases, jars with glass lids, decanters and perfume
bottles with stoppers, glass teacups; solid glass (blocks, prisms, faceted paperweights, marbles, a magnifier's
lens, a heart); PET bottles, clamshell boxes, disposable cups and acrylic blocks.

Every wall is a `loft` (scenes.geometry.loft): the vessel's profiles from `vessels.vessel_parts` (glass, the
liquid's glass-side face, its free surface) swept round one cross-section, so a filled square bottle keeps the
round vessels' split into surfaces that each know both sides. Relief is cut into a wall's outside only, never
deeper than 45 % of the wall, and fades out before the rim and the foot. Parts joined to glass (handles,
stoppers, lids) stand clear of it by a gap (`vessels.CAP_GAP` or more) as a cap does: glass touching glass
would make two coincident interfaces. The kind is the design, recorded by the family in scene.info["designs"].
"""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.description.families import Part, family
from clearstereo.scenes.description.scene import Shape
from clearstereo.scenes.geometry.loft import relief_offset, section_extent, section_rho
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers.objects import catmull_rom, round_points
from clearstereo.scenes.samplers.vessels import CAP_GAP, vessel_parts

JOIN_GAP = 3e-4  # metres between a glass handle's end and the wall it leaves (the wall's curve adds to it)


def _r(x: float) -> float:
    return round(float(x), 6)


def _clean(value):
    """Parameters as scene.json keeps them: floats rounded, tuples as lists."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    return _r(value)


def _loft(profile, section: dict, segments: int = 96, outward: str = "right", relief=None, mask=None, twist: float = 0.0) -> Shape:
    params = {"profile": round_points(profile), "section": _clean(section), "segments": segments, "outward": outward}
    if relief:
        params.update(relief=_clean(relief), relief_mask=[int(m) for m in mask], max_step=0.002)
    if twist:
        params["twist"] = _r(twist)
    return Shape("loft", params)


def _sweep(path, radius: float, sides: int = 16, aspect: float = 1.0) -> Shape:
    return Shape("sweep", {"path": [[_r(v) for v in p] for p in path], "radius": _r(radius), "sides": sides, "aspect": _r(aspect)})


def _outer_mask(profile, outer_len: int) -> list[int]:
    """1 on a vessel profile's outside (from the foot's edge to the rim's outer corner), 0 elsewhere."""
    return [1 if 1 <= i <= outer_len - 2 else 0 for i in range(len(profile))]


def _n_outer(z_ctrl, n: int) -> int:
    """How many points `vessel_parts` puts on a wall's outside: the axis, the foot's edge, the curve, the rim."""
    z, _ = catmull_rom(z_ctrl, np.ones(len(z_ctrl)), n)
    return len(z) + 4


def _vessel(rng, z, r, th, bottom, section, fill, relief=None, n=32, float_top=None, twist=0.0, segments=96):
    """Parts of a lofted open vessel: its glass (role vessel), and a liquid (its glass-side face, its free
    surface) when `fill` is a height. Relief on the glass's outside only."""
    profiles = vessel_parts(z, r, th, bottom, fill, n=n, float_top=float_top)
    mask = _outer_mask(profiles[0], _n_outer(z, n)) if relief else None
    parts = [Part("", "shaped_glass", _loft(profiles[0], section, segments, relief=relief, mask=mask, twist=twist), "vessel")]
    if fill is not None:
        parts.append(Part("_liquid", "liquid", _loft(profiles[1], section, segments, twist=twist), "liquid", outside_of=0))
        parts.append(Part("_liquid_surface", "liquid", _loft(profiles[2], section, segments, twist=twist), "liquid", body=1))
    return parts


def _fill(rng, filled: float, bottom: float, ceiling: float) -> float | None:
    return bottom + float(rng.uniform(0.2, 0.85)) * (ceiling - bottom) if rng.random() < filled else None


def _wall_radius(section: dict, z_ctrl, r_ctrl, z: float, theta: float, half_width: float, n: int = 32) -> float:
    """The largest radius the wall's outside reaches within `half_width` (metres) of height z and direction
    theta: where a handle's end must stand clear of."""
    zs, rs = catmull_rom(z_ctrl, r_ctrl, n)
    heights = np.linspace(z - half_width, z + half_width, 9)
    span = half_width / max(float(np.interp(z, zs, rs)), 1e-3)
    thetas = theta + np.linspace(-span, span, 9)
    th, hh = np.meshgrid(thetas, heights)
    return float((np.interp(hh, zs, rs) * section_rho(section, th, hh)).max())


def _handle(section, z_ctrl, r_ctrl, z0: float, z1: float, reach: float, grip: float, side: float = 1.0, aspect: float = 0.8) -> Part:
    """A glass handle in the xz plane on the +x (side 1) or -x (side -1) side: a C from height z1 down to z0,
    its two ends straight out of the wall and `JOIN_GAP` clear of it."""
    x_top = _wall_radius(section, z_ctrl, r_ctrl, z1, 0.0 if side > 0 else np.pi, grip) + JOIN_GAP
    x_bot = _wall_radius(section, z_ctrl, r_ctrl, z0, 0.0 if side > 0 else np.pi, grip) + JOIN_GAP
    out = max(x_top, x_bot) + reach
    t = np.linspace(0.0, np.pi, 15)[1:-1]
    zc, half = (z0 + z1) / 2, (z1 - z0) / 2
    arc = [
        [(x_top + (out - x_top) * np.sin(a) if a < np.pi / 2 else x_bot + (out - x_bot) * np.sin(a)), 0.0, zc + half * np.cos(a)] for a in t
    ]
    path = [[x_top, 0.0, z1], [x_top + 0.003, 0.0, z1], *arc, [x_bot + 0.003, 0.0, z0], [x_bot, 0.0, z0]]
    path = [[side * p[0], p[1], p[2]] for p in path]
    return Part("_handle", "shaped_glass", _sweep(path, grip, 14, aspect), "vessel", body=0)


def _cap(top: float, radius: float, rng) -> Part:
    hc = float(rng.uniform(0.012, 0.022))
    r = radius + 0.001
    z0, z1 = top + CAP_GAP, top + CAP_GAP + hc
    shape = Shape("revolve", {"profile": round_points([(0, z0), (r, z0), (r, z0), (r, z1), (r, z1), (0, z1)]), "segments": 64})
    return Part("_cap", "cap", shape, "cap")


def _neck_radius(section, r_top: float, top: float) -> float:
    """The outside radius of a lofted neck at the rim (its largest, all round)."""
    return float(r_top * section_rho(section, np.linspace(0, 2 * np.pi, 256, endpoint=False), top).max())


def _hole_radius(section: dict, z_ctrl, r_ctrl, th: float, z0: float, z1: float, n: int = 32) -> float:
    """The narrowest the inside of a lofted wall gets between heights z0 and z1 (all round): where a plug fits."""
    zs, rs = catmull_rom(z_ctrl, r_ctrl, n)
    heights = np.linspace(z0, z1, 25)
    th_grid, hh = np.meshgrid(np.linspace(0, 2 * np.pi, 128, endpoint=False), heights)
    return float(((np.interp(hh, zs, rs) - th) * section_rho(section, th_grid, hh)).min())


def _stopper(rng, hole: float, rim_out: float, top: float, faceted: bool, depth: float) -> Part:
    """A solid glass stopper: a plug `depth` down the neck (clear of its narrowest inside, `hole`, by 0.8 mm), a
    flange resting on the rim over the cap gap, a ball or a faceted knob."""
    stopper_section = {"shape": "polygon", "sides": int(rng.choice([6, 8])), "corner": 0.08} if faceted else {"shape": "circle"}
    extent = section_extent(stopper_section)[1]  # a faceted plug's corners must clear the neck too
    plug = (hole - 0.0008) / extent
    z0 = top + CAP_GAP
    flange, ft = (rim_out + 0.0015) / extent, float(rng.uniform(0.003, 0.005))
    kr = float(rng.uniform(1.1, 1.8)) * flange
    kh = float(rng.uniform(1.2, 2.2)) * kr
    stem = 0.35 * flange
    t0 = -np.arccos(stem / kr)  # the ball meets the flange where its radius is the stem's
    zc = z0 + ft + kh / 2 * abs(np.sin(t0))
    knob = [(kr * np.cos(t), zc + kh / 2 * np.sin(t)) for t in np.linspace(t0, np.pi / 2, 12)[1:-1]]
    profile = [(0, z0 - depth), (plug, z0 - depth), (plug, z0 - depth), (plug, z0), (plug, z0), (flange, z0), (flange, z0),
               (flange, z0 + ft), (flange, z0 + ft), (stem, z0 + ft), *knob, (0.0, zc + kh / 2)]  # fmt: skip
    return Part("_stopper", "shaped_glass", _loft(profile, stopper_section, 64, outward="volume"), "vessel", body=0)


def _lid(rng, section, r_top: float, top: float) -> Part:
    """A flat glass lid on a jar, of the jar's section, overhanging its rim by 2 mm, with a knob."""
    z0 = top + CAP_GAP
    r = r_top + 0.002
    t = float(rng.uniform(0.003, 0.006))
    rk, hk = float(rng.uniform(0.25, 0.4)) * r, float(rng.uniform(0.008, 0.015))
    profile = [
        (0, z0),
        (r, z0),
        (r, z0),
        (r, z0 + t),
        (r, z0 + t),
        (rk, z0 + t),
        (rk, z0 + t),
        (rk, z0 + t + hk),
        (rk, z0 + t + hk),
        (0, z0 + t + hk),
    ]
    return Part("_lid", "shaped_glass", _loft(profile, section, 96, outward="volume"), "vessel", body=0)


def _polygon(rng, sides=(6, 8), corner=(0.03, 0.15)) -> dict:
    return {"shape": "polygon", "sides": int(rng.choice(sides)), "corner": float(rng.uniform(*corner))}


def _square(rng, exponent=(4.0, 10.0), aspect=(0.7, 1.0)) -> dict:
    return {"shape": "superellipse", "exponent": float(rng.uniform(*exponent)), "aspect": float(rng.uniform(*aspect))}


def _bottle_profile(rng, rb: float, hb: float, rn: float) -> tuple[list, list, float]:
    hs, hn = float(rng.uniform(0.03, 0.05)), float(rng.uniform(0.03, 0.06))
    return [0, hb * 0.5, hb, hb + hs, hb + hs + hn], [rb, rb, rb * 0.97, rn, rn], hb


def _band(bottom: float, top: float, lo: float = 0.0, hi: float = 1.0) -> list[float]:
    """A relief band between fractions lo..hi of the outside, kept 4 mm from the foot and 6 mm from the rim."""
    z0, z1 = 0.004, top - 0.006
    return [z0 + lo * (z1 - z0), z0 + hi * (z1 - z0)]


VESSELS = (
    "square_bottle", "flat_flask", "faceted_bottle", "faceted_tumbler", "fluted_tumbler", "twisted_vase", "dimpled_mug",
    "jug", "whisky_tumbler", "shot_glass", "square_jar", "decanter", "perfume_bottle", "glass_teacup", "pressed_tumbler",
    "oval_vase",
)  # fmt: skip


def design_record(parts: list) -> dict:
    """What scene.info["designs"] keeps of a design: its section, its relief, whether it is round all the way
    (a body of revolution), and its parts."""
    shapes = [p.shape for p in parts]
    sections = sorted({s.params.get("section", {}).get("shape", "circle") for s in shapes if s.kind == "loft"})
    relief = sorted({b["kind"] for s in shapes if s.kind == "loft" for b in s.params.get("relief", ())})
    round_all = all(
        s.kind in ("revolve", "sphere", "cylinder", "torus") or (s.kind == "loft" and _is_round(s.params))
        for s, p in zip(shapes, parts)
        if p.role in ("vessel", "solid", "plastic") or p.family in ("shaped_glass", "solid_glass", "clear_plastic")
    )
    return {"sections": sections, "relief": relief, "revolved": bool(round_all), "parts": [p.suffix or "body" for p in parts]}


def _is_round(params: dict) -> bool:
    s = params.get("section", {})
    return (
        s.get("shape", "circle") == "circle"
        and s.get("aspect", 1.0) == 1.0
        and not s.get("ribs")
        and "spout" not in s
        and not params.get("relief")
    )


@family("shaped_glass", reads=("filled_prob", "capped_prob", "droplet_prob"), glass=True, record=("designs", design_record))
def shaped_glass_rand(rng: np.random.Generator, filled: float = 0.6, capped: float = 0.5, droplets: float = 0.0) -> tuple[str, list[Part]]:
    """A glass vessel that is not round: one of VESSELS, liquid inside with probability `filled`, bottles capped
    with probability `capped`, water droplets on its outside with probability `droplets` (no draw while 0)."""
    kind = VESSELS[int(rng.integers(len(VESSELS)))]
    parts = _VESSEL_SAMPLERS[kind](rng, filled, capped)
    if droplets > 0 and rng.random() < droplets:
        joined = [build_mesh(p.shape.kind, p.shape.params).vertices for p in parts[1:] if p.role != "liquid"]
        parts += _droplets(rng, parts[0].shape.params, int(rng.integers(3, 13)), joined)
    return kind, parts


DROPLET_GAP = 3e-4  # metres between a droplet's flat base and the glass under it, at its closest


def _wall_point(params: dict, theta: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Points of a lofted vessel's smooth outside (relief left out: it only cuts in) at (theta, z)."""
    p = np.asarray(params["profile"])
    mask = np.asarray(params.get("relief_mask", [1] * len(p)), bool) if params.get("relief") else None
    outer = p[1 : _outer_end(p) + 1] if mask is None else p[mask]
    outer = outer[np.argsort(outer[:, 1], kind="stable")]
    radius = np.interp(z, outer[:, 1], outer[:, 0]) * section_rho(params["section"], theta, z)
    angle = theta + params.get("twist", 0.0) * z
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), z], -1)


def _outer_end(p: np.ndarray) -> int:
    """The index of a vessel profile's rim corner: where the outside stops rising."""
    k = 1
    while k + 1 < len(p) and p[k + 1, 1] >= p[k, 1] and not (p[k + 1, 1] == p[k, 1] and p[k + 1, 0] < p[k, 0]):
        k += 1
    return k


def _droplets(rng, params: dict, count: int, avoid: list[np.ndarray]) -> list[Part]:
    """Water droplets on a vessel's outside: spherical caps 1-3 mm across, each's flat base `DROPLET_GAP` clear
    of the glass beneath it (the wall curves away; a spot where it does not is skipped), axis along the wall's
    normal, 5 mm or more from the parts in `avoid` (a handle, a lid). Water surfaces like any other: the labels
    see them."""
    p = np.asarray(params["profile"])
    z_lo, z_hi = 0.01, float(p[:, 1].max()) - 0.01
    parts = []
    for k in range(count):
        theta, z = float(rng.uniform(0, 2 * np.pi)), float(rng.uniform(z_lo, z_hi))
        a = float(rng.uniform(0.0005, 0.0015))
        h = a * float(rng.uniform(0.35, 0.7))
        e = 1e-5
        c = _wall_point(params, np.array(theta), np.array(z))
        dt = _wall_point(params, np.array(theta + e), np.array(z)) - _wall_point(params, np.array(theta - e), np.array(z))
        dz = _wall_point(params, np.array(theta), np.array(z + e)) - _wall_point(params, np.array(theta), np.array(z - e))
        n = np.cross(dt, dz)
        n /= np.linalg.norm(n)
        if n @ np.array([c[0], c[1], 0.0]) < 0:
            n = -n
        t1 = dz / np.linalg.norm(dz)
        t1 = t1 - (t1 @ n) * n
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        # the glass under the base, sampled on a ring and a cross: every point below the base's plane by the gap
        span = np.linspace(-1.0, 1.0, 7) * 2 * a / max(float(np.hypot(c[0], c[1])), 1e-3)
        th, zz = np.meshgrid(theta + span, z + np.linspace(-2 * a, 2 * a, 7))
        under = _wall_point(params, th, zz).reshape(-1, 3) - c
        if (under @ n).max() > DROPLET_GAP - 2e-4:
            continue  # the wall bulges towards the base here (a rib, a corner): no droplet
        if params.get("relief") and np.abs(relief_offset(params["relief"], th, zz, float(np.hypot(c[0], c[1])))).max() > 1e-6:
            continue  # on dimples, flutes or facets: a drop would stand off the hollow
        if any(np.linalg.norm(v - c, axis=1).min() < 0.005 for v in avoid):
            continue
        radius = (a * a + h * h) / (2 * h)
        arc = np.linspace(0.0, np.arcsin(a / radius), 8)
        cap = [(0.0, 0.0), (a, 0.0), *[(radius * np.sin(t), h - radius + radius * np.cos(t)) for t in arc[::-1][1:-1]], (0.0, h)]
        rot = tuple(tuple(_r(v) for v in row) for row in np.stack([t1, t2, n], 1))
        origin = c + DROPLET_GAP * n
        shape = Shape("revolve", {"profile": round_points(cap), "segments": 16})
        parts.append(Part(f"_drop{k}", "liquid", shape, "droplet", rotation=rot, offset=tuple(_r(v) for v in origin)))
    return parts


def _bottle_like(rng, filled, capped, section, rb, hb, rn_round, th, stopper=False, faceted_knob=False):
    """A bottle whose body has `section` and whose shoulder goes round into a neck of radius `rn_round`."""
    lo = section_extent(section)[0]
    z, r, hb = _bottle_profile(rng, rb, hb, rn_round / lo)
    section = {**section, "round_from": [hb, z[3] - 0.005]}
    bottom = float(rng.uniform(0.004, 0.01))
    th = min(th, rn_round / 4)
    parts = _vessel(rng, z, r, th, bottom, section, _fill(rng, filled, bottom, hb))
    top, rim = float(z[-1]), _neck_radius(section, r[-1], z[-1])
    if stopper:
        depth = float(rng.uniform(0.012, 0.02))
        hole = _hole_radius(section, z, r, th, top - depth - 0.002, top)
        parts.append(_stopper(rng, hole, rim, top, faceted_knob, depth))
    elif rng.random() < capped:
        parts.append(_cap(top, rim, rng))
    return parts


def _square_bottle(rng, filled, capped):
    rb, hb = float(rng.uniform(0.028, 0.04)), float(rng.uniform(0.1, 0.17))
    return _bottle_like(rng, filled, capped, _square(rng), rb, hb, float(rng.uniform(0.011, 0.015)), float(rng.uniform(0.002, 0.0035)))


def _flat_flask(rng, filled, capped):
    rb, hb = float(rng.uniform(0.04, 0.06)), float(rng.uniform(0.09, 0.14))
    section = _square(rng, (2.2, 3.5), (0.3, 0.45))
    return _bottle_like(rng, filled, capped, section, rb, hb, float(rng.uniform(0.009, 0.012)), float(rng.uniform(0.002, 0.003)))


def _faceted_bottle(rng, filled, capped):
    rb, hb = float(rng.uniform(0.028, 0.04)), float(rng.uniform(0.1, 0.17))
    return _bottle_like(rng, filled, capped, _polygon(rng), rb, hb, float(rng.uniform(0.011, 0.015)), float(rng.uniform(0.002, 0.0035)))


def _decanter(rng, filled, capped):
    rb, hb = float(rng.uniform(0.045, 0.06)), float(rng.uniform(0.1, 0.15))
    section = _square(rng, (3.0, 6.0), (0.85, 1.0)) if rng.random() < 0.5 else _polygon(rng, (6, 8, 12))
    return _bottle_like(rng, filled, 0.0, section, rb, hb, float(rng.uniform(0.014, 0.018)), float(rng.uniform(0.003, 0.005)), stopper=True)


def _perfume_bottle(rng, filled, capped):
    """Small and thick-walled, faceted or flat, a faceted stopper."""
    rb, hb = float(rng.uniform(0.025, 0.035)), float(rng.uniform(0.04, 0.07))
    section = _polygon(rng, (4, 6, 8), (0.05, 0.2)) if rng.random() < 0.5 else _square(rng, (3.0, 8.0), (0.45, 0.7))
    return _bottle_like(rng, 0.5 * filled, 0.0, section, rb, hb, float(rng.uniform(0.007, 0.01)), float(rng.uniform(0.005, 0.008)),
                        stopper=True, faceted_knob=True)  # fmt: skip


def _tumbler(rng, filled, section, relief_fn=None, h=(0.08, 0.12), rb=(0.03, 0.04), th=(0.002, 0.004), base=(0.006, 0.015), twist=0.0):
    hh, r0 = float(rng.uniform(*h)), float(rng.uniform(*rb))
    z, r = [0, hh / 2, hh], [r0, r0 * float(rng.uniform(1.0, 1.06)), r0 * float(rng.uniform(1.04, 1.18))]
    t, bottom = float(rng.uniform(*th)), float(rng.uniform(*base))
    relief = relief_fn(t, bottom, hh) if relief_fn else None
    return _vessel(rng, z, r, t, bottom, section, _fill(rng, filled, bottom, hh), relief=relief, twist=twist), (z, r, hh)


def _faceted_tumbler(rng, filled, capped):
    return _tumbler(rng, filled, _polygon(rng, (6, 8, 10, 12)), th=(0.0025, 0.005), base=(0.008, 0.02))[0]


def _fluted_tumbler(rng, filled, capped):
    cols = int(rng.integers(12, 25))

    def relief(t, bottom, h):
        return [{"kind": "flutes", "band": _band(bottom, h, 0.0, float(rng.uniform(0.5, 0.9))), "depth": 0.4 * t, "cols": cols}]

    return _tumbler(rng, filled, {"shape": "circle"}, relief, th=(0.003, 0.005))[0]


def _pressed_tumbler(rng, filled, capped):
    def relief(t, bottom, h):
        return [{"kind": "rings", "band": _band(bottom, h, 0.0, 0.6), "depth": 0.4 * t, "pitch": float(rng.uniform(0.005, 0.01))}]

    return _tumbler(rng, filled, {"shape": "circle"} if rng.random() < 0.5 else _polygon(rng, (8, 10, 12)), relief, th=(0.003, 0.005))[0]


def _whisky_tumbler(rng, filled, capped):
    """A heavy base (15-25 mm of glass) under cut-crystal diamonds or knurling."""
    kind = "facets" if rng.random() < 0.6 else "knurl"
    cols = int(rng.integers(10, 19))

    def relief(t, bottom, h):
        return [{"kind": kind, "band": _band(bottom, h, 0.0, float(rng.uniform(0.55, 0.8))), "depth": 0.42 * t, "cols": cols}]

    section = {"shape": "circle"} if rng.random() < 0.6 else _polygon(rng, (8, 10))
    return _tumbler(rng, filled, section, relief, h=(0.075, 0.1), rb=(0.035, 0.043), th=(0.003, 0.005), base=(0.015, 0.025))[0]


def _shot_glass(rng, filled, capped):
    """Small, a thick base knurled or faceted round its side (Booster's embossed shot glasses)."""
    kind = str(rng.choice(["knurl", "facets", "dimples"]))

    def relief(t, bottom, h):
        return [{"kind": kind, "band": [0.003, bottom + 0.004], "depth": 0.42 * t, "cols": int(rng.integers(10, 16)), "fade": 0.001}]

    section = {"shape": "circle"} if rng.random() < 0.5 else _polygon(rng, (6, 8, 10))
    return _tumbler(rng, filled, section, relief, h=(0.05, 0.07), rb=(0.018, 0.024), th=(0.0025, 0.004), base=(0.01, 0.02))[0]


def _twisted_vase(rng, filled, capped):
    h, r0 = float(rng.uniform(0.14, 0.24)), float(rng.uniform(0.03, 0.045))
    z = [0, h * 0.3, h * 0.75, h]
    r = [r0, r0 * float(rng.uniform(1.15, 1.4)), r0 * float(rng.uniform(0.7, 0.9)), r0 * float(rng.uniform(0.9, 1.2))]
    if rng.random() < 0.5:
        section = _polygon(rng, (5, 6, 8), (0.1, 0.3))
        turns = (2 * np.pi / section["sides"]) * float(rng.uniform(0.5, 1.5))
    else:
        section = {"shape": "circle", "ribs": int(rng.integers(6, 13)), "rib_depth": float(rng.uniform(0.05, 0.12))}
        turns = (2 * np.pi / section["ribs"]) * float(rng.uniform(0.5, 1.5))
    th, bottom = float(rng.uniform(0.0025, 0.004)), float(rng.uniform(0.006, 0.012))
    twist = float(rng.choice([-1.0, 1.0])) * turns / h
    return _vessel(rng, z, r, th, bottom, section, _fill(rng, 0.5 * filled, bottom, h * 0.7), twist=twist)


def _oval_vase(rng, filled, capped):
    h, r0 = float(rng.uniform(0.12, 0.22)), float(rng.uniform(0.04, 0.06))
    z, r = [0, h * 0.4, h * 0.85, h], [r0 * 0.8, r0, r0 * 0.75, r0 * 0.85]
    section = {"shape": "circle", "aspect": float(rng.uniform(0.45, 0.75))}
    th, bottom = float(rng.uniform(0.0025, 0.004)), float(rng.uniform(0.006, 0.012))
    return _vessel(rng, z, r, th, bottom, section, _fill(rng, 0.5 * filled, bottom, h * 0.8))


def _dimpled_mug(rng, filled, capped):
    """A beer mug: thick walls, rows of dimples, a heavy base, a glass handle."""
    cols = int(rng.integers(8, 13))

    def relief(t, bottom, h):
        return [
            {
                "kind": "dimples",
                "band": _band(bottom, h, 0.05, 0.95),
                "depth": 0.42 * t,
                "cols": cols,
                "size": float(rng.uniform(0.38, 0.46)),
            }
        ]

    parts, (z, r, h) = _tumbler(
        rng, filled, {"shape": "circle"}, relief, h=(0.11, 0.15), rb=(0.037, 0.045), th=(0.004, 0.006), base=(0.01, 0.018)
    )
    parts.append(_handle({"shape": "circle"}, z, r, h * 0.2, h * 0.8, float(rng.uniform(0.025, 0.035)), float(rng.uniform(0.006, 0.008))))
    return parts


def _glass_teacup(rng, filled, capped):
    section = {"shape": "circle"} if rng.random() < 0.6 else {"shape": "circle", "ribs": int(rng.integers(10, 17)), "rib_depth": 0.04}
    h, r0 = float(rng.uniform(0.055, 0.075)), float(rng.uniform(0.028, 0.035))
    z, r = [0, h * 0.4, h], [r0, r0 * 1.25, r0 * 1.4]
    th, bottom = float(rng.uniform(0.0018, 0.0028)), float(rng.uniform(0.004, 0.007))
    parts = _vessel(rng, z, r, th, bottom, section, _fill(rng, filled, bottom, h))
    parts.append(_handle(section, z, r, h * 0.3, h * 0.8, float(rng.uniform(0.015, 0.02)), float(rng.uniform(0.0035, 0.0045))))
    return parts


def _jug(rng, filled, capped):
    """A pitcher: a spout pulled out of the rim, the handle opposite it."""
    h, r0 = float(rng.uniform(0.14, 0.2)), float(rng.uniform(0.04, 0.055))
    z, r = [0, h * 0.45, h * 0.85, h], [r0, r0 * float(rng.uniform(1.05, 1.2)), r0 * float(rng.uniform(0.85, 0.95)), r0 * 0.95]
    base = {"shape": "circle"} if rng.random() < 0.6 else _square(rng, (2.5, 4.0), (0.8, 1.0))
    section = {**base, "spout": {"size": float(rng.uniform(0.25, 0.45)), "width": float(rng.uniform(0.25, 0.4)), "z": [h * 0.75, h]}}
    th, bottom = float(rng.uniform(0.0025, 0.004)), float(rng.uniform(0.006, 0.012))
    parts = _vessel(rng, z, r, th, bottom, section, _fill(rng, filled, bottom, h * 0.7))
    parts.append(_handle(section, z, r, h * 0.25, h * 0.75, float(rng.uniform(0.03, 0.04)), float(rng.uniform(0.006, 0.008)), side=-1.0))
    return parts


def _square_jar(rng, filled, capped):
    """A thick-walled square or oval jar, a glass lid of its section on most."""
    h, r0 = float(rng.uniform(0.08, 0.14)), float(rng.uniform(0.035, 0.05))
    z, r = [0, h * 0.5, h], [r0, r0, r0 * 0.97]
    section = _square(rng, (3.0, 6.0), (0.65, 1.0))
    th, bottom = float(rng.uniform(0.003, 0.006)), float(rng.uniform(0.006, 0.012))
    parts = _vessel(rng, z, r, th, bottom, section, _fill(rng, 0.5 * filled, bottom, h * 0.9))
    if rng.random() < 0.7:
        parts.append(_lid(rng, section, r[-1], h))
    return parts


_VESSEL_SAMPLERS = {
    "square_bottle": _square_bottle,
    "flat_flask": _flat_flask,
    "faceted_bottle": _faceted_bottle,
    "faceted_tumbler": _faceted_tumbler,
    "fluted_tumbler": _fluted_tumbler,
    "twisted_vase": _twisted_vase,
    "dimpled_mug": _dimpled_mug,
    "jug": _jug,
    "whisky_tumbler": _whisky_tumbler,
    "shot_glass": _shot_glass,
    "square_jar": _square_jar,
    "decanter": _decanter,
    "perfume_bottle": _perfume_bottle,
    "glass_teacup": _glass_teacup,
    "pressed_tumbler": _pressed_tumbler,
    "oval_vase": _oval_vase,
}

SOLIDS = ("glass_block", "glass_prism", "paperweight", "marble", "magnifier", "glass_heart")


@family("solid_glass", glass=True, record=("designs", design_record))
def solid_glass_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """Solid glass: a block with rounded edges, a triangular prism on its side, a faceted paperweight, a marble, a
    magnifier's lens in its metal rim with a handle, a heart lying flat."""
    kind = SOLIDS[int(rng.integers(len(SOLIDS)))]
    if kind == "glass_block":
        w, h = float(rng.uniform(0.03, 0.07)), float(rng.uniform(0.02, 0.08))
        section = _square(rng, (8.0, 20.0), (0.4, 1.0))
        shape = _loft([(0, 0), (w / 2, 0), (w / 2, 0), (w / 2, h), (w / 2, h), (0, h)], section, 96, outward="volume")
        return kind, [Part("", "solid_glass", shape, "solid")]
    if kind == "glass_prism":  # an optical prism lying on a face: its axis along x, a flat face on the table
        side, length = float(rng.uniform(0.025, 0.045)), float(rng.uniform(0.04, 0.09))
        inr = side / (2 * np.sqrt(3))  # an equilateral triangle's inradius
        section = {"shape": "polygon", "sides": 3, "corner": 0.0}
        shape = _loft(
            [(0, -length / 2), (inr, -length / 2), (inr, -length / 2), (inr, length / 2), (inr, length / 2), (0, length / 2)],
            section,
            12,
            outward="volume",
        )
        # the loft's axis to x, the facet whose normal is theta = 0 down onto the table
        rot = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))
        return kind, [Part("", "solid_glass", shape, "solid", rotation=rot, offset=(0.0, 0.0, _r(inr)))]
    if kind == "paperweight":  # a dome, faceted all round
        r0, h = float(rng.uniform(0.03, 0.045)), float(rng.uniform(0.03, 0.05))
        a = np.linspace(0, np.pi / 2, 10)
        dome = [(r0 * np.cos(t), h * np.sin(t)) for t in a]
        section = _polygon(rng, (8, 12, 16), (0.0, 0.0)) if rng.random() < 0.6 else {"shape": "circle"}
        relief = (
            None
            if section["shape"] == "polygon"
            else [{"kind": "facets", "band": [0.004, h * 0.7], "depth": 0.003, "cols": int(rng.integers(8, 14))}]
        )
        profile = [(0, 0), (r0, 0), *dome[:-1], (0, h)]
        mask = [0, 1, *([1] * (len(dome) - 1)), 0] if relief else None
        return kind, [Part("", "solid_glass", _loft(profile, section, 96, outward="volume", relief=relief, mask=mask), "solid")]
    if kind == "marble":
        rr = float(rng.uniform(0.007, 0.013))
        return kind, [
            Part("", "solid_glass", Shape("sphere", {"radius": _r(rr), "rings": 24, "segments": 48}), "solid", offset=(0.0, 0.0, _r(rr)))
        ]
    if kind == "magnifier":
        return kind, _magnifier(rng)
    # a heart lying flat, a lens-like thickness
    size, t = float(rng.uniform(0.03, 0.05)), float(rng.uniform(0.01, 0.018))
    a = np.linspace(-np.pi / 2, np.pi / 2, 11)
    profile = [(0.0, 0.0), *[(size * (0.75 + 0.25 * np.cos(x)), t / 2 + t / 2 * np.sin(x)) for x in a], (0.0, t)]
    return kind, [Part("", "solid_glass", _loft(profile, {"shape": "heart"}, 128, outward="volume"), "solid")]


def _magnifier(rng) -> list[Part]:
    """A biconvex lens in a metal ring lying on the table, a handle out of the ring along +x."""
    rl, ring_minor = float(rng.uniform(0.025, 0.04)), float(rng.uniform(0.003, 0.004))
    tl = 2 * (ring_minor - 0.0005) * float(rng.uniform(0.7, 1.0))  # held in the ring, clear of the table
    ring_major = rl + ring_minor + 0.0005
    zc = ring_minor
    a = np.linspace(-np.pi / 2, np.pi / 2, 17)
    sag = tl / 2
    lens = [(rl * np.cos(x), zc + sag * np.sin(x)) for x in a]
    lens = [(0.0, zc - sag), *lens[1:-1], (0.0, zc + sag)]
    ring = Shape("torus", {"major": _r(ring_major), "minor": _r(ring_minor), "rings": 16, "segments": 64})
    length = float(rng.uniform(0.07, 0.1))
    grip = ring_minor * float(rng.uniform(0.85, 1.0))  # lying on the table beside the ring
    handle = _sweep([[ring_major + ring_minor * 0.5, 0.0, zc], [ring_major + length, 0.0, zc]], grip, 12)
    return [
        Part("", "solid_glass", Shape("revolve", {"profile": round_points(lens), "segments": 64}), "solid"),
        Part("_ring", "kitchenware", ring, "kitchenware", offset=(0.0, 0.0, _r(zc))),
        Part("_handle", "kitchenware", handle, "grip"),
    ]


PLASTICS = ("pet_bottle", "square_pet_bottle", "clamshell", "disposable_cup", "acrylic_block")


@family("clear_plastic", reads=("filled_prob", "capped_prob"), glass=True, record=("designs", design_record))
def clear_plastic_rand(rng: np.random.Generator, filled: float = 0.6, capped: float = 0.5) -> tuple[str, list[Part]]:
    """Clear plastic: a PET bottle with moulded rings and a cap (round or square), a clamshell food box, a thin
    disposable cup, an acrylic block."""
    kind = PLASTICS[int(rng.integers(len(PLASTICS)))]
    if kind in ("pet_bottle", "square_pet_bottle"):
        return kind, _pet_bottle(rng, filled, capped, kind == "square_pet_bottle")
    if kind == "clamshell":  # a closed hollow box of 0.3-0.5 mm plastic
        w, h, t = float(rng.uniform(0.05, 0.08)), float(rng.uniform(0.04, 0.07)), float(rng.uniform(0.0003, 0.0005))
        section = _square(rng, (5.0, 10.0), (0.55, 0.85))
        profile = [
            (0, 0),
            (w, 0),
            (w, 0),
            (w, h),
            (w, h),
            (0, h),
            (0, h - t),
            (w - t, h - t),
            (w - t, h - t),
            (w - t, t),
            (w - t, t),
            (0, t),
        ]
        return kind, [Part("", "clear_plastic", _loft(profile, section, 96, outward="volume"), "plastic")]
    if kind == "disposable_cup":  # tapered, thin, a rolled rim, moulded ribs on some
        h, rb = float(rng.uniform(0.08, 0.11)), float(rng.uniform(0.022, 0.028))
        rt, t = rb * float(rng.uniform(1.3, 1.5)), float(rng.uniform(0.0003, 0.0005))
        section = {"shape": "circle"} if rng.random() < 0.5 else {"shape": "circle", "ribs": int(rng.integers(16, 30)), "rib_depth": 0.02}
        b = 0.0012  # the rolled rim: a bead of radius b on the wall's top, from its outside round to its inside
        rim = [(rt - t + b + b * np.cos(x), h - b + b * np.sin(x)) for x in np.linspace(-np.pi / 2, np.pi, 13)]
        profile = [(0.0, 0.0), (rb, 0.0), (rb, 0.0), (rt, h - 2 * b), *rim, (rt - t, h - 2 * b), (rb - t, t), (rb - t, t), (0.0, t)]
        return kind, [Part("", "clear_plastic", _loft(profile, section, 96, outward="volume"), "plastic", template="disposable_plastic")]
    w, h = float(rng.uniform(0.03, 0.06)), float(rng.uniform(0.01, 0.05))
    section = _square(rng, (10.0, 24.0), (0.5, 1.0))
    shape = _loft([(0, 0), (w / 2, 0), (w / 2, 0), (w / 2, h), (w / 2, h), (0, h)], section, 96, outward="volume")
    return kind, [Part("", "clear_plastic", shape, "plastic", template="acrylic")]


def _pet_bottle(rng, filled, capped, square: bool) -> list[Part]:
    """Moulded rings pressed into the whole 0.3 mm wall (both faces: the profile itself), a screw cap."""
    rb, hb = float(rng.uniform(0.028, 0.04)), float(rng.uniform(0.13, 0.2))
    section = _square(rng, (3.0, 6.0), (0.85, 1.0)) if square else {"shape": "circle"}
    lo = section_extent(section)[0]
    rn = float(rng.uniform(0.011, 0.0135)) / lo
    rings, depth = int(rng.integers(3, 7)), float(rng.uniform(0.0015, 0.003))
    zs = np.linspace(0.2 * hb, 0.75 * hb, 8 * rings + 1)
    rs = rb - depth * np.sin(np.pi * rings * (zs - zs[0]) / (zs[-1] - zs[0])) ** 8
    hs, hn = float(rng.uniform(0.035, 0.05)), float(rng.uniform(0.02, 0.03))
    z = [0.0, 0.08 * hb, *zs, hb, hb + hs, hb + hs + hn]
    r = [rb * 0.92, rb, *rs, rb * 0.97, rn, rn]
    if square:
        section = {**section, "round_from": [hb, hb + hs - 0.004]}
    th, bottom = float(rng.uniform(0.0003, 0.0005)), 0.004
    fill = _fill(rng, filled, bottom, hb)
    profiles = vessel_parts(z, r, th, bottom, fill, n=len(z) * 2)
    parts = [Part("", "clear_plastic", _loft(profiles[0], section, 64), "plastic", template="pet_plastic")]
    if fill is not None:
        parts.append(Part("_liquid", "liquid", _loft(profiles[1], section, 64), "liquid", outside_of=0))
        parts.append(Part("_liquid_surface", "liquid", _loft(profiles[2], section, 64), "liquid", body=1))
    if rng.random() < max(capped, 0.5):
        parts.append(_cap(z[-1], _neck_radius(section, r[-1], z[-1]), rng))
    return parts
