"""Several illuminations of one scene, as Booster records each of its scenes under several lighting set-ups:
the same geometry, materials and cameras (so the same ground truth, computed once), other lights.

An illumination changes only what emits or lights: the key light brought from another side; lamps moved,
dimmed, re-coloured or switched off; lamps with a size (fixtures: geometry the labels see) left where they stand,
the key's fixture off and its other side's on, the others dimmed, re-coloured or off; ceiling panels dimmed, re-coloured or off (a
panel that is off is a dark panel, still there); the sun turned about the vertical or gone (window light off); the
sky or environment map turned and made brighter or darker. Each illumination k >= 1 draws from its own stream,
(seeds.ILLUMINATION, k) of the sample's seed, so illumination k is the same whatever K is.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np

from clearstereo import seeds
from clearstereo.materials.spec import Material
from clearstereo.scenes.description.scene import Scene
from clearstereo.scenes.samplers.fixtures import OFF
from clearstereo.scenes.samplers.lights import colour_temperature, other_side


def relight(scene: Scene, seed: np.random.SeedSequence, k: int, cfg) -> Scene:
    """Illumination k (>= 1) of `scene`: a copy with its lights, emitters and environment drawn anew from
    `cfg.lights` ranges (scenes.description.config.LightConfig). Objects, shapes, transforms and the rig are untouched."""
    if k < 1:
        raise ValueError(f"illumination index: expected >= 1, got {k}")
    rng = seeds.rng(seed, seeds.ILLUMINATION, k)
    out = copy.deepcopy(scene)
    room = np.asarray(scene.info.get("room", {}).get("size", [np.inf, np.inf, np.inf]), float)
    lights = []
    key = scene.info.get("key_light") or {}
    for i, light in enumerate(out.lights):
        if key.get("placed") and i == key["light"]:  # the dominant light from another side, brighter or dimmer
            lights.append(_key_moved(light, np.asarray(key["target"], float), rng, room))
            continue
        if light.kind == "sun":
            if rng.random() < 0.4:  # the window light off: cloud, or a blind down
                continue
            d = np.asarray(light.direction, float)
            a = np.deg2rad(rng.uniform(-40, 40))
            c, s = np.cos(a), np.sin(a)
            d = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])  # turned about the vertical
            lights.append(dataclasses.replace(light, direction=tuple(float(v) for v in d), color=_scaled(light.color, rng)))
            continue
        if rng.random() < 0.3:  # switched off
            continue
        colour, kelvin = _recoloured(light.color, light.temperature_k, rng, cfg)
        pos = np.asarray(light.position, float) + rng.uniform(-0.6, 0.6, 3) * [1, 1, 0.2]
        if np.isfinite(room).all():  # still inside the room (the floor at z = 0), under the ceiling
            pos = np.clip(pos, [-room[0] / 2 + 0.1, -room[1] / 2 + 0.1, 0.3], [room[0] / 2 - 0.1, room[1] / 2 - 0.1, room[2] - 0.08])
        moved = {"position": tuple(float(v) for v in pos), "color": colour, "temperature_k": kelvin}
        if light.kind == "spot":  # still aimed where it was aimed
            aim = np.asarray(light.position, float) + np.asarray(light.direction, float)
            moved["direction"] = tuple(float(v) for v in (aim - pos) / np.linalg.norm(aim - pos))
        lights.append(dataclasses.replace(light, **moved))
    out.lights = lights
    # Lamps with a size are geometry: they stay. The key light's fixture goes off and its other side's comes on
    # (x0.5-1.5 the power); the other lamps are dimmed, re-coloured or switched off.
    fixtures = {f["emitter"]: f for f in scene.info.get("fixtures", [])}
    material_of = {o.name: o.material for o in out.objects}
    keys = [fx for fx in fixtures.values() if fx.get("other_side")]
    for fx in keys:
        on, off = material_of[fx["other_side"]], material_of[fx["emitter"]]
        out.materials[on] = Material(kind="emitter", color=_scaled(out.materials[off].color, rng, (0.5, 1.5)))
        out.materials[off] = dataclasses.replace(OFF)
    done = {fx["emitter"] for fx in keys} | {fx["other_side"] for fx in keys}
    for obj in out.objects:
        m = out.materials[obj.material]
        if m.kind != "emitter" or obj.name in done:
            continue
        if obj.name in fixtures:
            colour = (0.0, 0.0, 0.0) if rng.random() < 0.3 else _recoloured(m.color, fixtures[obj.name]["temperature_k"], rng, cfg)[0]
            out.materials[obj.material] = dataclasses.replace(m, color=tuple(colour))
            continue
        off = rng.random() < 0.3
        radiance = 0.0 if off else float(rng.uniform(*cfg.lights.area_radiance))
        colour = colour_temperature(rng, cfg)[0]  # white where the scene has no colour temperatures
        out.materials[obj.material] = dataclasses.replace(m, color=tuple(radiance * c for c in colour))
    env = out.environment
    if env is not None:
        change = {"intensity": float(rng.uniform(*cfg.lights.environment_intensity))}
        if env.kind == "envmap":
            change["rotation_deg"] = round(float(rng.uniform(0, 360)), 4)
        out.environment = dataclasses.replace(env, **change)
    out.info = {**out.info, "illumination": int(k)}
    return out


def _key_moved(light, target: np.ndarray, rng, room: np.ndarray):
    """The key light turned 60-180 degrees about the vertical through the objects (the other way where a wall
    stands that way), at the same distance where the walls allow, its power x0.5-1.5."""
    moved = other_side(light, target, rng, room)
    return dataclasses.replace(moved, color=_scaled(light.color, rng, (0.5, 1.5)))


def _scaled(colour, rng, factor=(0.4, 1.6)) -> tuple[float, float, float]:
    f = float(rng.uniform(*factor))
    return tuple(float(c) * f for c in colour)


def _recoloured(colour, kelvin, rng, cfg):
    """A lamp's new colour: its power scaled, and a new colour temperature where the scene uses them."""
    power = float(np.mean(colour)) * float(rng.uniform(0.3, 2.0))
    if kelvin is None or cfg.lights.temperature_k is None:
        return _scaled(colour, rng), kelvin
    rgb, k = colour_temperature(rng, cfg)
    return tuple(power * c / max(float(np.mean(rgb)), 1e-9) for c in rgb), k
