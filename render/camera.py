"""What a camera does between the light reaching it and the 8-bit image: white balance, exposure, an optional
sensor (vignetting, blur, shot and read noise, each view its own; through a Bayer mosaic and its demosaicing
and optionally a JPEG where the sensor has `cfa`, render.sensor), and a tone curve. The renderers' linear
images (denoised first, where denoising is on) go in; ground truth never passes through here.

The settings come from `scene.info["camera"]` (drawn by the scene sampler from `scene.camera`); a scene
without it is developed as before: no white balance, clip and sRGB-encode.
"""

from __future__ import annotations

import logging

import numpy as np

from clearstereo import seeds
from clearstereo.colour import LUMA, linear_to_srgb
from clearstereo.render import sensor as sensor_model
from clearstereo.scenes.description.config import SensorConfig
from clearstereo.scenes.description.scene import Scene

GAIN_RANGE = (0.4, 2.5)  # white-balance gains beyond these are a scene with no neutral in it, not a colour cast
AUTO_EXPOSURE_PERCENTILE, AUTO_EXPOSURE_RANGE = 99.0, (0.02, 16.0)
# Where auto exposure puts the 99th percentile of the brightest channel: 0.9 of white for a plain sRGB
# encoding; for the filmic curve the input the shoulder takes to 0.86 (white tables and walls stay off white).
AUTO_EXPOSURE_TARGET = {"srgb": 0.9, "filmic": 1.6}
MID_GREY, CENTRE_SIGMA = 0.18, 0.5  # metered exposure: the mean brought to 18 % grey; the centre weight's width
METERED_RANGE = (1e-4, 1e4)  # the renderers' radiance has no fixed scale: only a black image is out of range
MAX_GAIN = SensorConfig.max_gain  # a sensor's gain range above its base (ISO 100 to 1600) unless it says: a darker scene stays darker
# A fixed exposure that leaves more than this share of the left view near white (every channel within an eighth
# of white: a filmic shoulder washes out before it clips) or near black (every channel under 1/32 of white) is
# named once a process: "metered" or "auto" would have exposed it.
BADLY_EXPOSED_SHARE = 0.5
log = logging.getLogger("clearstereo.render")
_warned: set[str] = set()


def settings(scene: Scene) -> dict:
    cam = scene.info.get("camera") or {}
    return {"white_balance": cam.get("white_balance", "none"), "tone": cam.get("tone", "srgb"), "sensor": cam.get("sensor")}


def _illuminant(scene: Scene, meshes: list | None = None) -> np.ndarray:
    """The scene lights' mean colour, each weighted by its power on the order of what reaches the objects:
    lamps by intensity, area emitters by radiance x area, the sun by irradiance, the sky by its intensity.
    `meshes`: the scene's world meshes where the caller has them (else built here, if an emitter needs them)."""
    total = np.zeros(3)
    for light in scene.lights:
        total += np.asarray(light.color, float) * (4 * np.pi if light.kind != "sun" else 1.0)
    for k, obj in enumerate(scene.objects):
        m = scene.materials[obj.material]
        if m.kind == "emitter":
            meshes = scene.world_meshes() if meshes is None else meshes
            t = meshes[k].triangles
            area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
            total += np.asarray(m.color, float) * area * np.pi
    env = scene.environment
    if env is not None and env.kind == "gradient":
        total += np.mean([env.horizon, env.zenith], axis=0) * env.intensity * np.pi
    return total if total.max() > 0 else np.ones(3)


def white_balance_gains(scene: Scene, left: np.ndarray, mode: str, meshes: list | None = None) -> np.ndarray:
    """Per-channel gains (green fixed at 1) that make the estimated illuminant neutral: grey world (the mean
    of the left view's well-exposed pixels, the top 1 % and the black ones left out) or the scene's lights."""
    if mode == "none":
        return np.ones(3)
    if mode == "lights":
        est = _illuminant(scene, meshes)
    else:
        rgb = left[..., :3].reshape(-1, 3).astype(np.float64)
        peak = rgb.max(axis=1)
        keep = (peak > 1e-4) & (peak < np.percentile(peak, 99.0))
        est = rgb[keep].mean(axis=0) if keep.sum() > 16 else np.ones(3)
    gains = est[1] / np.maximum(est, 1e-12)
    return np.clip(gains, *GAIN_RANGE)


def exposure_of(scene: Scene, left: np.ndarray, tone: str = "srgb") -> float:
    """The scale applied to both (white-balanced) linear views (scene.info['exposure'], default 1)."""
    setting = scene.info.get("exposure", 1.0)
    if setting == "metered":
        ev = float((scene.info.get("camera") or {}).get("exposure_ev", 0.0))
        return float(np.clip(MID_GREY * 2.0**ev / max(metered_luminance(left), 1e-9), *METERED_RANGE))
    if setting != "auto":
        return float(setting)
    # the brightest channel, not luminance: warm lamps and sunlit patches clip in red long before luminance does
    p = float(np.percentile(left[..., :3].max(axis=-1), AUTO_EXPOSURE_PERCENTILE))
    return float(np.clip(AUTO_EXPOSURE_TARGET[tone] / max(p, 1e-6), *AUTO_EXPOSURE_RANGE))


def metered_luminance(linear: np.ndarray) -> float:
    """What a camera's centre-weighted meter reads: the mean linear luminance (Rec. 709) under a Gaussian
    weight that falls to exp(-2) at the corners (a patch at the centre reads more than twice what the same patch
    in a corner does)."""
    h, w = linear.shape[:2]
    y, x = np.mgrid[0:h, 0:w]
    r2 = (((x + 0.5) - w / 2) ** 2 + ((y + 0.5) - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)  # 1 at a corner
    weight = np.exp(-r2 / (2 * CENTRE_SIGMA**2))
    lum = linear[..., :3] @ LUMA
    return float((weight * lum).sum() / weight.sum())


def filmic(x: np.ndarray) -> np.ndarray:
    """A film-like tone curve: a slight toe, a linear middle and a shoulder that approaches white without
    clipping (Narkowicz's rational fit of the ACES reference tone scale, normalised to approach 1)."""
    x = np.maximum(x, 0.0)
    # scaled by 2.43 / 2.51 so that it tends to white instead of crossing it (the fit reaches 1 at x = 7.2)
    return x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14) * (2.43 / 2.51)


def apply_sensor(img: np.ndarray, sensor: dict, rng: np.random.Generator) -> np.ndarray:
    """Vignetting and blur (the lens), then shot and read noise on each channel of each pixel of an exposed,
    white-balanced linear image (the sensor without a colour filter array, `cfa: none`)."""
    lens = sensor_model.vignette_and_blur(img, sensor["vignetting"], sensor["blur_px"])
    return sensor_model.photosite_noise(lens, sensor["shot"], sensor["read"], rng)


def develop(
    scene: Scene, images: dict[str, np.ndarray], render_seed: int, metered: dict | None = None, meshes: list | None = None
) -> tuple[dict[str, np.ndarray], dict]:
    """The 8-bit sRGB views of a scene's linear renders, and what was done (for meta.json). `metered`: the
    record of another set-up of the same scene whose exposure and white balance to keep (one metering for the
    scene, `camera.meter: scene`) instead of metering these images anew. `meshes`: the scene's world meshes,
    where the caller built them (the lights' white balance weighs emitters by their area)."""
    s = settings(scene)
    if metered is not None:
        gains, exposure = np.asarray(metered["white_balance"]["gains"], float), float(metered["exposure"])
    else:
        gains = white_balance_gains(scene, images["left"], s["white_balance"], meshes)
        exposure = exposure_of(scene, images["left"][..., :3] * gains, s["tone"])
    sensor = sensor_at(s["sensor"], exposure)
    out = {}
    for k, view in enumerate(("left", "right")):
        rng = seeds.rng(render_seed, k, seeds.SENSOR_NOISE)  # each view its own noise, from the render seed and the view
        if sensor is not None and sensor.get("cfa", "none") != "none":  # a mosaic: noise before the white balance
            lin = sensor_model.capture(images[view][..., :3] * exposure, gains, sensor, rng)
        else:
            lin = images[view][..., :3] * (gains * exposure)
            lin = apply_sensor(lin, sensor, rng) if sensor is not None else lin
        display = filmic(lin) if s["tone"] == "filmic" else np.clip(lin, 0.0, 1.0)
        out[view] = np.floor(linear_to_srgb(display) * 255.0 + 0.5).astype(np.uint8)
        if sensor is not None and sensor.get("jpeg_quality"):
            out[view] = sensor_model.jpeg(out[view], sensor["jpeg_quality"])
    setting = scene.info.get("exposure", 1.0)
    if metered is None and setting not in ("auto", "metered"):
        _warn_fixed_exposure(float(setting), out["left"])
    record = {"exposure": exposure, "white_balance": {"mode": s["white_balance"], "gains": [round(float(g), 6) for g in gains]}}
    ev = (scene.info.get("camera") or {}).get("exposure_ev")
    if ev is not None:
        record["exposure_ev"] = ev
    record["tone"] = s["tone"]
    record["sensor"] = sensor
    return out, record


def _warn_fixed_exposure(factor: float, left8: np.ndarray) -> None:
    """A fixed camera.exposure is a plain factor on the renderer's linear radiance (1 = as rendered, 2 = one stop
    brighter): with no metering nothing keeps the image in range, so say when most of it is clipped or crushed."""
    washed = float((left8 >= 224).all(axis=-1).mean())
    crushed = float((left8 <= 8).all(axis=-1).mean())
    for share, what, way in ((washed, "washed out (near white)", "lower"), (crushed, "crushed (near black)", "higher")):
        if share > BADLY_EXPOSED_SHARE and what not in _warned:
            _warned.add(what)
            log.warning(
                "camera.exposure %g (a factor on the linear render: 1 = as rendered, 2 = one stop brighter) leaves "
                "%.0f %% of the left view %s: try a %s factor, or exposure: metered (a camera's metering) or auto",
                factor,
                100 * share,
                what,
                way,
            )


def sensor_at(sensor: dict | None, exposure: float) -> dict | None:
    """The sensor's noise at this exposure: above its base exposure the gain rises with it (fewer photons per
    output level), multiplying the shot-noise variance and the read-noise deviation by the same factor."""
    if sensor is None or sensor.get("base_exposure") is None:
        return sensor
    gain = float(np.clip(exposure / float(sensor["base_exposure"]), 1.0, sensor.get("max_gain", MAX_GAIN)))
    return {**sensor, "gain": round(gain, 6), "shot": sensor["shot"] * gain, "read": sensor["read"] * gain}
