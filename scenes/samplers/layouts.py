"""Seeded scene layouts (each registered under its name in `scenes.description.config.LAYOUTS`): tabletop (ClearGrasp/TranScene-like), flying (FlyingThings-like),
tiny, room (`scenes.samplers.room`) and blend (a user's .blend, `scenes.worlds.blendroom`), and the scene builder they share.

A sample's randomness comes from one SeedSequence of (dataset seed, sample index); each stream (camera,
objects, materials, lights, sensor) is derived from it by key (`clearstereo.seeds`), never by spawning, so any
sample can be regenerated alone and changing, say, the object count does not change the lighting.
"""

from __future__ import annotations

import numpy as np

from clearstereo import seeds
from clearstereo.fileio import user_folder_files
from clearstereo.materials.library import load_library
from clearstereo.scenes.description.config import LAYOUT_SAMPLERS, SceneConfig, SensorConfig, layout
from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.description.presets import SENSOR_PROFILES
from clearstereo.scenes.description.scene import (
    Environment,
    Scene,
    Shape,
    StereoRig,
    look_at,
    trs,
)
from clearstereo.scenes.geometry.texel import fit_resolutions, texel_width
from clearstereo.scenes.samplers import objects as fam
from clearstereo.scenes.samplers.builder import Builder
from clearstereo.scenes.samplers.fixtures import size_lamps
from clearstereo.scenes.samplers.lights import add_sun, colour_temperature, key_light
from clearstereo.scenes.samplers.placement import Resting, bounds, place_objects, rig_rand
from clearstereo.scenes.samplers.validate import ENV_SUFFIXES
from clearstereo.schema import from_dict

SAMPLER_VERSION = 1


def sample_seed(dataset_seed: int, index: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(dataset_seed), int(index)])


def _texture_repeats(cfg: SceneConfig) -> float:
    """Background texture repeats scale with the image width, so texture cells stay several pixels wide
    (a checker finer than a pixel aliases to noise that neither a matcher nor the photometric check can use)."""
    return round(cfg.width / 480.0, 6)


def _environment(rng: np.random.Generator, cfg: SceneConfig) -> Environment:
    if cfg.lights.environment_dir:
        files = user_folder_files(cfg.lights.environment_dir, ENV_SUFFIXES, "scene.lights.environment_dir")
        path = files[int(rng.integers(len(files)))]
        return Environment(
            kind="envmap",
            path=str(path.resolve()),
            rotation_deg=round(float(rng.uniform(0, 360)), 4),
            intensity=float(rng.uniform(*cfg.lights.environment_intensity)),
        )
    warm = rng.uniform(0.85, 1.0, 3)
    return Environment(
        kind="gradient",
        intensity=float(rng.uniform(*cfg.lights.environment_intensity)),
        horizon=tuple(float(v) for v in warm),
        zenith=tuple(float(v) for v in rng.uniform([0.3, 0.4, 0.6], [0.7, 0.8, 1.0])),
        ground=tuple(float(v) for v in rng.uniform(0.15, 0.4, 3)),
    )


def _area_lights(
    rng: np.random.Generator, cfg: SceneConfig, b: Builder, centre: np.ndarray, up_dist: tuple[float, float], spread: float
) -> None:
    for k in range(int(rng.integers(cfg.lights.area_lights[0], cfg.lights.area_lights[1] + 1))):
        pos = centre + np.array([rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(*up_dist)])
        m = look_at(pos, centre)  # its +z, the quad's emitting side, faces the centre
        size, radiance = float(rng.uniform(0.3, 0.6) * spread * 2), float(rng.uniform(*cfg.lights.area_radiance))
        b.emitter(f"light{k}", m, size, radiance, colour_temperature(rng, cfg)[0])


@layout("tabletop")
def tabletop_rand(rng_cam, rng_obj, rng_light, cfg: SceneConfig, b: Builder) -> StereoRig:
    cam = cfg.camera
    target = np.array([0.0, 0.0, 0.05])
    d, e, a = rng_cam.uniform(*cam.distance), np.deg2rad(rng_cam.uniform(*cam.elevation_deg)), np.deg2rad(rng_cam.uniform(*cam.azimuth_deg))
    eye = target + d * np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])
    rig = rig_rand(rng_cam, cfg, look_at(eye, target + rng_cam.uniform(-0.03, 0.03, 3)))

    tex = _texture_repeats(cfg)
    b.add("table", "background", Shape("quad", {"size": [4.0, 4.0], "uv_scale": 6.0 * tex}), trs())
    wall_y = rng_obj.uniform(0.35, 0.9)
    rx = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # quad +z -> -y: the wall faces the camera
    b.add("wall", "background", Shape("quad", {"size": [4.0, 2.5], "uv_scale": 4.0 * tex}), trs((0, wall_y, 1.25), rx))

    def propose(rng, family, shape, vertices):
        obj = Resting.draw(rng, cfg, vertices, FAMILIES[family].lying_prob if shape.kind == "cylinder" else 0.0)
        return obj.at(np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.25, wall_y - obj.radius - 0.01)]), 0.0)

    place_objects(rng_obj, cfg, b, propose)
    _area_lights(rng_light, cfg, b, target, (1.2, 1.8), 0.8)
    add_sun(rng_light, cfg, b)
    return rig


@layout("flying")
def flying_rand(rng_cam, rng_obj, rng_light, cfg: SceneConfig, b: Builder, depth=(1.5, 7.0), backdrop=(9.0, 14.0)) -> StereoRig:
    eye = np.array([0.0, 0.0, 1.5])
    target = eye + np.array([rng_cam.uniform(-0.15, 0.15), 1.0, rng_cam.uniform(-0.1, 0.1)])
    rig = rig_rand(rng_cam, cfg, look_at(eye, target))
    pose = np.asarray(rig.pose)
    tan_x = rig.width / (2 * rig.fx)
    tan_y = rig.height / (2 * rig.fy)
    zb = rng_obj.uniform(*backdrop)
    # Backdrop quad facing the camera, covering the view with a margin for the right camera.
    back = pose.copy()
    back[:3, 3] = pose[:3, 3] + pose[:3, 2] * zb
    back[:3, 1] *= -1  # flip y and z: the quad's +z faces the camera, det stays +1
    back[:3, 2] *= -1
    size = [2.6 * zb * tan_x + 2 * rig.baseline, 2.6 * zb * tan_y]
    b.add("backdrop", "background", Shape("quad", {"size": size, "uv_scale": 3.0 * _texture_repeats(cfg)}), back)
    scale_lo, scale_hi = cfg.objects.scale

    def propose(rng, family, shape, vertices):
        s = float(rng.uniform(scale_lo, scale_hi))
        rot = fam.random_rotation(rng)
        lo, hi = bounds(vertices, rot, s)
        radius = float(np.linalg.norm(hi - lo) / 2)
        z = rng.uniform(max(depth[0], radius + 0.3), min(depth[1], zb - radius - 0.2))
        cam_pt = np.array([rng.uniform(-0.9, 0.9) * z * tan_x, rng.uniform(-0.9, 0.9) * z * tan_y, z])
        centre = pose[:3, :3] @ cam_pt + pose[:3, 3]
        return centre, radius, np.asarray(trs(centre - (lo + hi) / 2, rot, s))

    place_objects(rng_obj, cfg, b, propose)
    _area_lights(rng_light, cfg, b, eye - pose[:3, 2] * 1.0, (1.0, 2.0), 1.5)
    add_sun(rng_light, cfg, b)
    return rig


@layout("tiny")
def tiny_rand(rng_cam, rng_obj, rng_light, cfg: SceneConfig, b: Builder) -> StereoRig:
    return flying_rand(rng_cam, rng_obj, rng_light, cfg, b, depth=(1.0, 2.5), backdrop=(3.0, 4.0))


def _camera_processing(seed: np.random.SeedSequence, cfg: SceneConfig) -> dict | None:
    """What the camera does to the image (render.camera), where it does anything: recorded in scene.info.
    The sensor's draws come from their own stream (seeds.SENSOR), so turning it on changes nothing else
    in the scene."""
    cam = cfg.camera
    plain = (cam.white_balance, cam.tone, cam.sensor.enabled, cam.meter) == ("none", "srgb", False, "each_setup")
    if plain and cam.exposure != "metered":
        return None
    sensor = _sensor(seed, cam.sensor) if cam.sensor.enabled else None
    out = {"white_balance": cam.white_balance, "tone": cam.tone, "sensor": sensor}
    if cam.exposure == "metered":  # its own stream: metering changes no other draw
        out["exposure_ev"] = round(float(seeds.rng(seed, seeds.EXPOSURE).uniform(*cam.exposure_ev)), 6)
    if cam.meter != "each_setup":
        out["meter"] = cam.meter
    return out


def _sensor(seed: np.random.SeedSequence, cfg: SensorConfig) -> dict:
    """The scene's sensor: its profile (drawn by weight from its own stream, so that a custom sensor's draws are
    those of before profiles), then its values drawn from that profile's ranges. Keys beyond the first model's
    are recorded only where they do something."""
    name = None
    if cfg.profiles:
        names = list(cfg.profiles)
        p = np.array([cfg.profiles[n] for n in names], float)
        name = names[int(seeds.rng(seed, seeds.SENSOR, 1).choice(len(names), p=p / p.sum()))]
        if name != "custom":
            cfg = from_dict(SensorConfig, SENSOR_PROFILES[name], f"camera profile {name}:")
    rng = seeds.rng(seed, seeds.SENSOR)
    sensor = {k: round(float(rng.uniform(*getattr(cfg, k))), 6) for k in ("shot", "read", "blur_px", "vignetting")}
    if name is not None:
        sensor["profile"] = name
    if cfg.base_exposure is not None:
        sensor["base_exposure"] = cfg.base_exposure
        if cfg.max_gain != SensorConfig.max_gain:
            sensor["max_gain"] = cfg.max_gain
    if cfg.cfa != "none":
        sensor.update(cfa=cfg.cfa, demosaic=cfg.demosaic, chroma_denoise_px=round(float(rng.uniform(*cfg.chroma_denoise_px)), 6))
    if cfg.jpeg_quality is not None:
        sensor["jpeg_quality"] = int(rng.integers(cfg.jpeg_quality[0], cfg.jpeg_quality[1] + 1))
    return sensor


def scene_rand(seed: np.random.SeedSequence, cfg: SceneConfig, library: dict[str, dict] | None = None) -> Scene:
    """One procedural scene. Deterministic in (seed, cfg, library); `seed` is read, never advanced."""
    library = load_library(cfg.materials.library) if library is None else library
    rng_cam, rng_obj, rng_mat, rng_light = (seeds.rng(seed, k) for k in (seeds.CAMERA, seeds.OBJECTS, seeds.MATERIALS, seeds.LIGHTS))
    b = Builder(cfg, library, rng_mat)
    rig = LAYOUT_SAMPLERS[cfg.layout](rng_cam, rng_obj, rng_light, cfg, b)
    env = b.environment or _environment(rng_light, cfg)
    camera = _camera_processing(seed, cfg)
    if camera is not None:
        b.info["camera"] = camera
    if "exposure" not in b.info and cfg.camera.exposure != 1.0:  # every layout develops as asked (room's own above)
        b.info["exposure"] = cfg.camera.exposure
    entropy = seed.entropy if isinstance(seed.entropy, int) else [int(v) for v in seed.entropy]
    info = {"layout": cfg.layout, "sampler_version": SAMPLER_VERSION, "seed_entropy": entropy, **b.info}
    scene = Scene(rig=rig, objects=b.objects, materials=b.materials, environment=env, lights=b.lights, info=info)
    if b.aim is not None and cfg.lights.key > 0:  # its own stream, after everything else: no other draw moves
        scene.info["key_light"] = key_light(seeds.rng(seed, seeds.KEY_LIGHT), cfg, scene, **b.aim)
    if cfg.lights.lamp_radius is not None or cfg.lights.key_radius is not None:  # its own stream too, and last
        fixtures = size_lamps(scene, seeds.rng(seed, seeds.LAMP_SIZE), cfg)
        if fixtures:
            scene.info["fixtures"] = fixtures
    if cfg.materials.texel_width is not None:
        fit_resolutions(scene, texel_width(cfg.materials.texel_width, cfg.width))
    return scene
