"""Light sources of the procedural scenes: colour temperature, lamps (point and spot) and a sun with its sky."""

from __future__ import annotations

import dataclasses

import numpy as np

from clearstereo.colour import LUMA
from clearstereo.scenes.description.scene import Environment, Light

# CIE 1931 2-degree colour matching functions as the multi-lobe Gaussian fit of Wyman, Sloan and Shirley
# (JCGT 2013): (weight, mean nm, sigma below the mean, sigma above).
_CMF = {
    "x": ((1.056, 599.8, 37.9, 31.0), (0.362, 442.0, 16.0, 26.7), (-0.065, 501.1, 20.4, 26.2)),
    "y": ((0.821, 568.8, 46.9, 40.5), (0.286, 530.9, 16.3, 31.1)),
    "z": ((1.217, 437.0, 11.8, 36.0), (0.681, 459.0, 26.0, 13.8)),
}
_XYZ_TO_LINEAR_SRGB = np.array([[3.2406, -1.5372, -0.4986], [-0.9689, 1.8758, 0.0415], [0.0557, -0.2040, 1.0570]])


def _cmf(lobes, nm: np.ndarray) -> np.ndarray:
    out = np.zeros_like(nm)
    for w, mu, lo, hi in lobes:
        sigma = np.where(nm < mu, lo, hi)
        out += w * np.exp(-0.5 * ((nm - mu) / sigma) ** 2)
    return out


def blackbody_rgb(kelvin: float) -> tuple[float, float, float]:
    """Linear sRGB (Rec. 709 primaries) colour of a black body at `kelvin`, scaled to luminance 1."""
    nm = np.arange(380.0, 781.0, 1.0)
    lam = nm * 1e-9
    planck = 1.0 / (lam**5 * (np.exp(1.438777e-2 / (lam * kelvin)) - 1.0))  # the constants cancel in the scaling
    xyz = np.array([(planck * _cmf(_CMF[c], nm)).sum() for c in "xyz"])
    rgb = np.clip(_XYZ_TO_LINEAR_SRGB @ (xyz / xyz[1]), 0.0, None)
    return tuple(float(v) for v in rgb / (0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]))


def colour_temperature(rng: np.random.Generator, cfg) -> tuple[tuple[float, float, float], float | None]:
    """An indoor light's colour of unit luminance and its temperature: a black body at a kelvin drawn from
    cfg.lights.temperature_k, or white (None) where that is unset (drawing nothing)."""
    if cfg.lights.temperature_k is None:
        return (1.0, 1.0, 1.0), None
    kelvin = float(rng.uniform(*cfg.lights.temperature_k))
    return blackbody_rgb(kelvin), kelvin


def lamp_rand(rng: np.random.Generator, cfg, ceiling: float, target: np.ndarray, spread: float, inside=None) -> Light:
    """A ceiling lamp above the scene's centre: a bare bulb (point) or a spot aimed at the objects; kept within
    +-inside (x, y half extents of the room) when given."""
    rgb, kelvin = colour_temperature(rng, cfg)
    pos = target + np.array([rng.uniform(-spread, spread), rng.uniform(-spread, spread), 0.0])
    pos[2] = ceiling
    if inside is not None:
        pos[:2] = np.clip(pos[:2], -np.asarray(inside), inside)
    strength = float(rng.uniform(*cfg.lights.lamp_intensity))
    common = {
        "color": tuple(round(strength * c, 6) for c in rgb),
        "position": tuple(float(v) for v in pos),
        "temperature_k": None if kelvin is None else round(kelvin, 2),
    }
    if rng.random() < cfg.lights.spot_share:
        aim = target + rng.uniform(-0.3, 0.3, 3) * np.array([1.0, 1.0, 0.0]) - pos
        direction = tuple(float(v) for v in aim / np.linalg.norm(aim))
        return Light(kind="spot", direction=direction, cone_deg=round(float(rng.uniform(20.0, 45.0)), 4), **common)
    return Light(kind="point", **common)


def sun_and_sky(rng: np.random.Generator, cfg, towards: np.ndarray | None = None) -> tuple[Light, Environment]:
    """A sun (parallel light, 4500-6500 K) and a sky brightened around it. `towards`: a horizontal direction the
    sun should roughly lie in (a window's outside), so its light falls into the room."""
    az = np.arctan2(towards[1], towards[0]) + rng.uniform(-0.6, 0.6) if towards is not None else rng.uniform(0, 2 * np.pi)
    elev = rng.uniform(np.deg2rad(15.0), np.deg2rad(55.0))
    to_sun = np.array([np.cos(elev) * np.cos(az), np.cos(elev) * np.sin(az), np.sin(elev)])
    kelvin = float(rng.uniform(4500.0, 6500.0))
    irradiance = float(rng.uniform(*cfg.lights.sun_irradiance))
    sun = Light(
        kind="sun",
        color=tuple(round(irradiance * c, 6) for c in blackbody_rgb(kelvin)),
        direction=tuple(float(-v) for v in to_sun),
        temperature_k=round(kelvin, 2),
    )
    sky = Environment(
        kind="sky",
        intensity=float(rng.uniform(*cfg.lights.environment_intensity)),
        horizon=tuple(float(v) for v in rng.uniform([0.85, 0.85, 0.8], [1.0, 1.0, 1.0])),
        zenith=tuple(float(v) for v in rng.uniform([0.15, 0.3, 0.6], [0.35, 0.5, 0.95])),
        ground=tuple(float(v) for v in rng.uniform([0.15, 0.13, 0.1], [0.35, 0.32, 0.28])),
        sun_direction=tuple(float(v) for v in to_sun),
        glow=round(float(rng.uniform(2.0, 6.0)), 4),
    )
    return sun, sky


def add_sun(rng: np.random.Generator, cfg, builder, towards: np.ndarray | None = None) -> None:
    """With probability cfg.lights.sun (and no environment_dir), a sun and its sky for the builder's scene.
    Draws nothing when the chance is 0, so layouts without a sun keep their random streams."""
    if cfg.lights.sun > 0 and not cfg.lights.environment_dir and rng.random() < cfg.lights.sun:
        sun, builder.environment = sun_and_sky(rng, cfg, towards)
        builder.lights.append(sun)


def fill_irradiance(scene, target: np.ndarray, ceiling: bool) -> float:
    """The luminance of the irradiance on an upward surface at `target` from the scene's lights (lamps, spots
    within their cone, the sun, ceiling panels and, without a ceiling, the sky), shadows ignored: the fill a
    key light is made stronger than."""
    e = 0.0
    for light in scene.lights:
        lum = float(np.asarray(light.color) @ LUMA)
        if light.kind == "sun":
            e += lum * max(0.0, -light.direction[2])
            continue
        v = target - np.asarray(light.position)
        r = float(np.linalg.norm(v))
        if light.kind == "spot" and np.dot(v / r, light.direction) < np.cos(np.deg2rad(light.cone_deg)):
            continue
        e += lum * max(0.0, -v[2] / r) / r**2
    emitters = [k for k, o in enumerate(scene.objects) if scene.materials[o.material].kind == "emitter"]
    for k, mesh in zip(emitters, scene.world_meshes(only=emitters)):
        radiance = float(np.asarray(scene.materials[scene.objects[k].material].color) @ LUMA)
        t = mesh.triangles
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])  # length: twice the area
        v = target - t.mean(1)
        r = np.linalg.norm(v, axis=1)
        cos_e, cos_r = np.maximum((n * v).sum(1) / (np.linalg.norm(n, axis=1) * r), 0), np.maximum(-v[:, 2] / r, 0)
        e += radiance * float((0.5 * np.linalg.norm(n, axis=1) * cos_e * cos_r / r**2).sum())
    env = scene.environment
    if not ceiling and env is not None and env.kind in ("sky", "gradient", "constant"):
        e += np.pi * env.intensity * 0.5  # an open sky of about half its intensity's radiance over the hemisphere
    return e


MIN_KEY_DISTANCE = 0.3  # metres: nearer, the lamp would stand over the objects, not beside them


def beside(target: np.ndarray, azimuth: float, dist: float, height: float, size) -> np.ndarray:
    """The point `height` above `target` and `dist` from it horizontally at `azimuth`, the distance shortened
    (never the direction) to stay 0.15 m inside the walls, and 0.1 m under the ceiling."""
    w, d, h = size
    u = np.array([np.cos(azimuth), np.sin(azimuth)])
    lim = np.array([w / 2 - 0.15, d / 2 - 0.15])
    t = dist
    for i in range(2):
        if abs(u[i]) > 1e-9:
            t = min(t, max((np.sign(u[i]) * lim[i] - target[i]) / u[i], 0.0))
    return np.array([target[0] + t * u[0], target[1] + t * u[1], min(target[2] + height, h - 0.1)])


def fan(first: float, lo: int, hi: int) -> list[float]:
    """Azimuth offsets to try, in degrees: the one drawn, its mirror, then lo..hi every 20 degrees either way."""
    return [first, -first, *(sign * a for a in range(lo, hi + 1, 20) for sign in (1.0, -1.0))]


def beside_any(target, view: float, offsets: list[float], dist: float, height: float, size) -> tuple[float, np.ndarray]:
    """(offset, point): the first azimuth offset (degrees from `view`) whose point `beside` the target is at
    least MIN_KEY_DISTANCE away (the walls allowing), else the one that gets farthest."""
    best = None
    for off in offsets:
        pos = beside(target, view + np.deg2rad(off), dist, height, size)
        reach = float(np.linalg.norm(pos[:2] - target[:2]))
        if reach >= min(MIN_KEY_DISTANCE, dist):
            return float(off), pos
        best = max(best or (reach, off, pos), (reach, off, pos), key=lambda b: b[0])
    return float(best[1]), best[2]


def other_side(light: Light, target: np.ndarray, rng: np.random.Generator, room) -> Light:
    """The key light from another side: turned 60-180 degrees about the vertical through `target` (the other way
    where a wall stands that way), at the same distance and height where the walls allow; a spot aimed at `target`
    from there."""
    v = np.asarray(light.position, float) - target
    turn = float(rng.choice([-1.0, 1.0]) * rng.uniform(60.0, 180.0))
    dist, az = float(np.hypot(v[0], v[1])), float(np.arctan2(v[1], v[0]))
    pos = beside_any(target, az, fan(turn, 60, 180), dist, v[2], room)[1]
    moved = {"position": tuple(float(x) for x in pos)}
    if light.kind == "spot":
        moved["direction"] = tuple(float(x) for x in (target - pos) / np.linalg.norm(target - pos))
    return dataclasses.replace(light, **moved)


def key_light(rng: np.random.Generator, cfg, scene, target, eye, size, ceiling: bool) -> dict:
    """With probability cfg.lights.key, a dominant lamp or spot beside the table (a desk lamp, a spot, a bright
    window's light), from the side: 40-140 degrees of azimuth from the camera, `key_height` metres above the
    support, `key_distance` away, `key_ratio` times the fill's irradiance at the objects, so they cast visible
    shadows on their support and the other lights become fill. Appended to scene.lights; returns its record."""
    lc = cfg.lights
    if not rng.random() < lc.key:
        return {"placed": False}
    target, eye = np.asarray(target, float), np.asarray(eye, float)
    view = np.arctan2(*(eye[:2] - target[:2])[::-1])
    side = float(rng.choice([-1.0, 1.0]) * rng.uniform(40.0, 140.0))
    dist, height = float(rng.uniform(*lc.key_distance)), float(rng.uniform(*lc.key_height))
    side, pos = beside_any(target, view, fan(side, 40, 140), dist, height, size)  # a wall that side: another
    fill = fill_irradiance(scene, target, ceiling)
    ratio = float(rng.uniform(*lc.key_ratio))
    v = target - pos
    r = float(np.linalg.norm(v))
    intensity = ratio * max(fill, 1e-3) * r**2 / max(-v[2] / r, 0.1)  # I cos / r^2 = ratio x fill
    rgb, kelvin = colour_temperature(rng, cfg)
    common = {
        "color": tuple(round(intensity * c, 6) for c in rgb),
        "position": tuple(round(float(c), 6) for c in pos),
        "temperature_k": None if kelvin is None else round(kelvin, 2),
    }
    if rng.random() < lc.spot_share:
        light = Light(kind="spot", direction=tuple(float(c) for c in v / r), cone_deg=round(float(rng.uniform(30.0, 50.0)), 4), **common)
    else:
        light = Light(kind="point", **common)
    scene.lights.append(light)
    return {
        "placed": True,
        "light": len(scene.lights) - 1,
        "kind": light.kind,
        "ratio": round(ratio, 6),
        "fill_irradiance": round(fill, 6),
        "azimuth_from_camera_deg": round(side, 4),
        "target": [round(float(c), 6) for c in target],
    }
