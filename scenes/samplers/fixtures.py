"""Lamps with a size: a room's point lamps and spots made into the fixtures a real room has, whose shadows have
a penumbra that widens with distance.

A bare bulb is a sphere that emits from its whole surface; a spot is a disc that emits into a shade (an open can)
whose opening cuts the beam. Both are geometry, so the labels see them as any surface where a camera does, and
both renderers draw them as the area emitters they are (Mitsuba's `area`, Cycles' Emission, front faces only).
Each keeps the light's intensity towards the objects: a sphere of radius r and radiance L has intensity
L pi r^2 in every direction, a disc L pi r^2 cos(theta) about its axis, so L = I / (pi r^2) keeps the far-field
power of the point light (4 pi I) and the spot's intensity on its axis. Sizes come from their own stream
(seeds.LAMP_SIZE), after every other draw: a scene without sized lamps draws exactly what it drew before.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from clearstereo.materials.spec import Material
from clearstereo.scenes.description.scene import Light, SceneObject, Shape, material_key, trs
from clearstereo.scenes.samplers.lights import other_side

SHADE_WALL = 0.004  # metres: the shade's sheet
SHADE_GREY = (0.08, 0.08, 0.08)  # painted black: the beam is the opening's, with little spill from its inside
OFF = Material(kind="diffuse", color=(0.8, 0.8, 0.8))  # a lamp switched off: its pale bulb or diffuser
DISC_INSET = 0.001  # the disc just inside the shade's closed end (never on it: no coplanar faces)


def axis_to(direction) -> np.ndarray:
    """A rotation taking local -z to `direction` (a spot's shade opens along it)."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    z = -d
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], 1)


def shade_profile(radius: float, depth: float) -> list[list[float]]:
    """(r, z) of a can open at the bottom, closed at z = 0, of inner radius `radius`, `depth` deep: a closed
    solid (the sheet's thickness between its inside and outside), hard edges at the rim and the top."""
    r, t, d = radius, SHADE_WALL, depth
    return [[0.0, t], [r + t, t], [r + t, t], [r + t, -d], [r + t, -d], [r, -d], [r, -d], [r, 0.0], [r, 0.0], [0.0, 0.0]]


def radiance_of(light: Light, radius: float) -> tuple[float, float, float]:
    """The radiance a bulb or disc of `radius` emits to give `light`'s intensity (I = L pi r^2)."""
    return tuple(float(c) / (np.pi * radius**2) for c in light.color)


def fixture(light: Light, radius: float, name: str, objects: list, materials: dict, lit: bool = True) -> dict:
    """Appends the fixture of `light` (a point: a bulb; a spot: a disc in a shade) with an emitting part of
    `radius` metres, switched off (a pale diffuse bulb or disc) unless `lit`; returns its record for
    scene.info['fixtures']."""
    radius = round(float(radius), 6)  # as recorded: the radiance follows the recorded size
    emit = material_key(len(materials), "lamp")
    materials[emit] = Material(kind="emitter", color=radiance_of(light, radius)) if lit else dataclasses.replace(OFF)
    record = {"kind": "bulb" if light.kind == "point" else "spot", "radius": radius, "emitter": f"{name}_emitter"}
    if light.kind == "point":
        objects.append(
            SceneObject(
                f"{name}_emitter", Shape("sphere", {"radius": radius, "rings": 16, "segments": 32}), emit, trs(light.position), "light"
            )
        )
        return record
    # the half-lit edge of the beam where the spot's cone was: the disc seen half through the opening
    depth = radius / np.tan(np.deg2rad(light.cone_deg))
    rot = axis_to(light.direction)
    # the can's closed end sits at the light's position, so its disc sits where the lamp was
    pose = trs(light.position, rot)
    disc = [[0.0, -DISC_INSET], [radius, -DISC_INSET]]  # drawn outwards: its front (the emitting face) is -z
    objects.append(
        SceneObject(f"{name}_emitter", Shape("revolve", {"profile": disc, "segments": 32, "outward": "right"}), emit, pose, "light")
    )
    shade = material_key(len(materials), "lamp_shade")
    materials[shade] = Material(kind="diffuse", color=SHADE_GREY)
    objects.append(
        SceneObject(f"{name}_shade", Shape("revolve", {"profile": shade_profile(radius, depth), "segments": 32}), shade, pose, "light")
    )
    return {**record, "shade_depth": round(float(depth), 6), "cone_deg": light.cone_deg}


CEILING_GAP = 0.05  # metres between a fixture's top and the ceiling (the panels hang 2-3 cm under it)


def _below_ceiling(position, radius: float, scene) -> tuple[float, float, float]:
    """`position` lowered where a fixture of `radius` (its shade's wall too, at any tilt) would reach within
    CEILING_GAP of the room's ceiling."""
    height = (scene.info.get("room") or {}).get("size", [0.0, 0.0, np.inf])[2]
    x, y, z = (float(c) for c in position)
    return x, y, min(z, height - CEILING_GAP - radius - SHADE_WALL)


def _other_side(light: Light, radius: float, key: dict, scene, rng: np.random.Generator) -> dict:
    """The key light's fixture on another side of the objects (lights.other_side), switched off."""
    room = np.asarray(scene.info.get("room", {}).get("size", [np.inf, np.inf, np.inf]), float)
    moved = other_side(light, np.asarray(key["target"], float), rng, room)
    moved = dataclasses.replace(moved, position=_below_ceiling(np.round(moved.position, 6), radius, scene))
    return fixture(moved, radius, "key_lamp_other", scene.objects, scene.materials, lit=False)


def size_lamps(scene, rng: np.random.Generator, cfg) -> list[dict]:
    """Every point lamp and spot of `scene` made a fixture where cfg.lights gives them a size (`lamp_radius`
    for the room's lamps, `key_radius` for its key light): the Light leaves scene.lights, the fixture joins the
    objects, after all others. Returns the fixtures' records (the light each was, its size, its parts)."""
    lc = cfg.lights
    key = scene.info.get("key_light") or {}
    kept, records = [], []
    for i, light in enumerate(scene.lights):
        is_key = bool(key.get("placed")) and i == key["light"]
        sizes = lc.key_radius if is_key else lc.lamp_radius
        if light.kind == "sun" or sizes is None:
            kept.append(light)
            continue
        radius = round(float(rng.uniform(*sizes)), 6)
        light = dataclasses.replace(light, position=_below_ceiling(light.position, radius, scene))
        name = "key_lamp" if is_key else f"lamp{len(records)}"
        record = fixture(light, radius, name, scene.objects, scene.materials)
        records.append({**record, "key": is_key, "intensity": list(light.color), "temperature_k": light.temperature_k})
        if is_key:  # its other side: a lamp of its own, off here, that further lighting set-ups switch on
            records[-1]["other_side"] = _other_side(light, radius, key, scene, rng)["emitter"]
    if key.get("placed"):  # the key light: a fixture now, or its index among the lights that are left
        sized = next((r["emitter"] for r in records if r["key"]), None)
        if sized is not None:
            key["light"], key["fixture"] = None, sized
        else:
            key["light"] = next(j for j, lt in enumerate(kept) if lt is scene.lights[key["light"]])
    scene.lights = kept
    return records
