"""Containers people put glass near, as compound objects: a vessel and the parts that go with it (liquid
inside, cap, printed label). Each part is its own scene object with its own family and material role.

Liquid inside glass is modelled without coincident surfaces: below the fill line the glass's inner wall *is*
the liquid's glass-side surface (a dielectric whose outside index is the glass's, so it refracts with the
relative index), and the free surface is a liquid-air interface. The glass keeps the rest of its boundary.
A clear liquid floating on another (oil on water) adds one liquid-liquid interface: the lower liquid's top face,
whose outside index is the floating liquid's. Every interface is one surface that knows both of its sides.
"""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.description.families import Part, family
from clearstereo.scenes.description.scene import Shape
from clearstereo.scenes.samplers.objects import catmull_rom, round_points

SEGMENTS = 64
CAP_GAP = 2e-4  # metres: a cap rests on the rim, a label stands off the wall, never coplanar


def _walls(z_ctrl, r_ctrl, thickness: float, bottom: float, n: int):
    z, r = catmull_rom(z_ctrl, r_ctrl, n)
    r = np.maximum(r, 2.5 * thickness)
    keep = z > bottom
    zi = np.concatenate([[bottom], z[keep]])
    ri = np.interp(zi, z, r) - thickness
    return z, r, zi, ri


def vessel_parts(
    z_ctrl, r_ctrl, thickness: float, bottom: float, fill: float | None, n: int = 24, float_top: float | None = None
) -> list[list[list[float]]]:
    """Profiles (r, z) of an open vessel with walls: [vessel] when empty, else [vessel above the fill line plus
    its outside, liquid's glass-side surface, liquid's free surface]; with `float_top` (a floating liquid from
    the fill line up to it) also [its glass-side band, its free surface], and the liquid's top face is then the
    liquid-liquid interface. All use outward = "right"."""
    z, r, zi, ri = _walls(z_ctrl, r_ctrl, thickness, bottom, n)
    outer = [(0.0, z[0]), (r[0], z[0]), *zip(r, z), (r[-1], z[-1]), (r[-1] - thickness, z[-1])]
    inner_down = list(zip(ri[::-1], zi[::-1]))  # rim to bottom
    if fill is None:
        return [round_points([*outer, *inner_down, inner_down[-1], (0.0, bottom)])]
    fill = float(np.clip(fill, bottom + 1e-3, zi[-1] - 1e-3))
    top = fill if float_top is None else float(np.clip(float_top, fill + 1e-3, zi[-1] - 1e-3))
    ring, top_ring = (float(np.interp(fill, zi, ri)), fill), (float(np.interp(top, zi, ri)), top)
    above = [p for p in inner_down if p[1] > top]
    below_up = [p for p in inner_down[::-1] if p[1] < fill]  # bottom to the fill line
    vessel = [*outer, *above, top_ring]
    wetted = [(0.0, bottom), below_up[0], *below_up, ring]  # axis -> wall -> up: its right side is the glass
    surface = [ring, (0.0, fill)]  # towards the axis: its right side is up (air, or the floating liquid)
    out = [vessel, wetted, surface]
    if float_top is not None:  # the floating liquid's wall band (fill line up to its top) and its free surface
        out += [[ring, *(p for p in inner_down[::-1] if fill < p[1] < top), top_ring], [top_ring, (0.0, top)]]
    return [round_points(p) for p in out]


def _revolve(profile) -> Shape:
    return Shape("revolve", {"profile": profile, "segments": SEGMENTS, "outward": "right"})


def _outer_radius(profile, z0: float, z1: float) -> float:
    p = np.asarray(profile)
    band = p[(p[:, 1] >= z0) & (p[:, 1] <= z1)]
    return float(band[:, 0].max()) if len(band) else float(p[:, 0].max())


CONTAINERS = ("tumbler", "jar", "bottle", "wine_glass", "beaker", "flask", "carafe")


@family("container", reads=("filled_prob", "capped_prob", "labelled_prob", "layered_prob"), glass=True, occluder=True)
def container_rand(
    rng: np.random.Generator, filled: float = 0.6, capped: float = 0.5, labelled: float = 0.4, layered: float = 0.0
) -> tuple[str, list[Part]]:
    """A glass container, liquid inside with probability `filled` (fill level random), with a floating liquid
    on it (oil on water) with probability `layered` of the filled ones, bottles and jars capped and labelled
    with the given probabilities."""
    kind = CONTAINERS[int(rng.integers(len(CONTAINERS)))]
    th = float(rng.uniform(0.0015, 0.003))
    z, rr, bottom, th, neck = _profile(rng, kind, th)
    top = float(z[-1])
    fill = float_top = None
    if rng.random() < filled:
        ceiling = (top if neck is None or kind != "bottle" else float(z[2])) - bottom
        fill = bottom + float(rng.uniform(0.15, 0.85)) * ceiling
        if layered > 0 and rng.random() < layered:  # a floating layer between the fill line and the liquid ceiling
            float_top = fill + float(rng.uniform(0.2, 0.5)) * max(bottom + 0.95 * ceiling - fill, 2e-3)
    profiles = vessel_parts(z, rr, th, bottom, fill, n=32, float_top=float_top)
    if kind == "wine_glass":  # replace the bowl's bottom cap by a solid foot and stem
        rf, tf, rs = rng.uniform(0.03, 0.045), rng.uniform(0.003, 0.005), 0.005
        foot = round_points([(0.0, 0.0), (rf, 0.0), (rf, 0.0), (rf, tf), (rf, tf), (rs * 1.8, tf + 0.004), (rs, tf + 0.012), (rs, z[0])])
        profiles[0] = foot + profiles[0][2:]
    parts = [Part("", "glassware", _revolve(profiles[0]), "vessel")]
    if float_top is not None:  # the floating liquid first: the liquid under it takes its index as outside
        parts.append(Part("_floating", "liquid", _revolve(profiles[3]), "floating", outside_of=0))
        parts.append(Part("_floating_surface", "liquid", _revolve(profiles[4]), "floating", body=1))
        parts.append(Part("_liquid", "liquid", _revolve(profiles[1]), "liquid", outside_of=0, distinct_from=1))
        parts.append(Part("_liquid_surface", "liquid", _revolve(profiles[2]), "liquid", outside_of=1, body=3))
    elif fill is not None:
        parts.append(Part("_liquid", "liquid", _revolve(profiles[1]), "liquid", outside_of=0))
        parts.append(Part("_liquid_surface", "liquid", _revolve(profiles[2]), "liquid", body=1))
    parts += _cap_and_label(rng, kind, profiles[0], top, neck, capped, labelled)
    return kind, parts


def _profile(rng: np.random.Generator, kind: str, th: float):
    """The outer wall's control points of a container kind: (z, r, bottom thickness, wall thickness, neck
    radius where it takes a cap, else None)."""
    neck = None
    if kind == "tumbler":
        h, rb = rng.uniform(0.08, 0.13), rng.uniform(0.028, 0.04)
        z, rr, bottom = [0, h / 2, h], [rb, rb * rng.uniform(1.02, 1.1), rb * rng.uniform(1.08, 1.25)], rng.uniform(0.006, 0.015)
    elif kind == "jar":
        h, rb = rng.uniform(0.08, 0.16), rng.uniform(0.035, 0.055)
        z, rr, bottom = [0, h * 0.5, h * 0.85, h], [rb, rb, rb * 0.92, rb * 0.9], rng.uniform(0.004, 0.008)
        neck = rb * 0.9
    elif kind in ("bottle", "carafe"):
        rb, hb = rng.uniform(0.03, 0.045), rng.uniform(0.12, 0.2)
        hs, rn, hn = rng.uniform(0.03, 0.06), rng.uniform(0.011, 0.016), rng.uniform(0.03, 0.07)
        if kind == "carafe":
            rn, hn = rn * 1.8, hn * 0.6
        z, rr, bottom = [0, hb * 0.5, hb, hb + hs, hb + hs + hn], [rb, rb, rb * 0.97, rn, rn], rng.uniform(0.004, 0.01)
        th = min(th, rn / 4)
        neck = rn if kind == "bottle" else None
    elif kind == "beaker":
        h, rb = rng.uniform(0.07, 0.12), rng.uniform(0.03, 0.045)
        z, rr, bottom = [0, h / 2, h], [rb, rb, rb * 1.02], rng.uniform(0.003, 0.005)
    elif kind == "flask":  # Erlenmeyer
        h, rb = rng.uniform(0.1, 0.16), rng.uniform(0.04, 0.06)
        rn = rb * rng.uniform(0.25, 0.35)
        z, rr, bottom = [0, h * 0.1, h * 0.6, h * 0.7, h], [rb, rb, rn * 1.1, rn, rn], rng.uniform(0.003, 0.006)
        th = min(th, rn / 4)
    else:  # wine glass: the bowl on a solid stem and foot
        hs, hb, rbw = rng.uniform(0.05, 0.09), rng.uniform(0.06, 0.1), rng.uniform(0.035, 0.05)
        z, rr, bottom = [hs, hs + hb * 0.15, hs + hb * 0.5, hs + hb], [0.005, rbw * 0.75, rbw, rbw * rng.uniform(0.72, 0.95)], hs + 0.005
    return z, rr, bottom, th, neck


def _cap_and_label(rng, kind: str, wall, top: float, neck, capped: float, labelled: float) -> list[Part]:
    """A screw cap on a necked container, a printed label around a bottle or jar, each with its probability."""
    parts = []
    if neck is not None and rng.random() < capped:
        r_out = _outer_radius(wall, top - 0.01, top) + 0.001
        hc = float(rng.uniform(0.012, 0.025))
        cap = [
            [0.0, top + CAP_GAP],
            [r_out, top + CAP_GAP],
            [r_out, top + CAP_GAP],
            [r_out, top + CAP_GAP + hc],
            [r_out, top + CAP_GAP + hc],
            [0.0, top + CAP_GAP + hc],
        ]
        parts.append(Part("_cap", "cap", Shape("revolve", {"profile": round_points(cap), "segments": SEGMENTS}), "cap"))
    if kind in ("bottle", "jar") and rng.random() < labelled:
        z0, z1 = top * 0.15, top * (0.45 if kind == "bottle" else 0.7)
        rl = _outer_radius(wall, z0, z1) + 0.0005
        label = Shape("revolve", {"profile": round_points([(rl, z0), (rl, z1)]), "segments": SEGMENTS, "outward": "right"})
        parts.append(Part("_label", "label", label, "label", aspect=round(2 * np.pi * rl / (z1 - z0), 6)))
    return parts
