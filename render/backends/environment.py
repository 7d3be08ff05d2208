"""Distant lighting shared by the backends, as one latitude-longitude image: the sky gradient, or a user's HDR
environment map (OpenEXR or Radiance .hdr), in Blender's equirectangular convention. Backends whose own
convention differs shift it (see MITSUBA_COLUMN_SHIFT)."""

from __future__ import annotations

import numpy as np

from clearstereo.fileio import read_hdr
from clearstereo.scenes.description.scene import Environment

ENVMAP_SIZE = (512, 1024)  # canonical (height, width) the maps are resampled to
# Mitsuba's envmap (y up, turned to our z up) shows column u where Blender shows u + 1/4: measured by looking
# along +x, +y, -x, -y in both (tests/scenes/test_environment.py).
MITSUBA_COLUMN_SHIFT = 0.25


def environment_image(env: Environment, width: int = 128, height: int = 64) -> np.ndarray:
    """(height, width, 3) float32 linear radiance; row 0 looks straight up (world +z), the last row down."""
    if env.kind == "envmap":
        return envmap_image(env)
    if env.kind == "sky":
        width, height = SKY_WIDTH, SKY_WIDTH // 2
    elev = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi
    s = np.sin(elev)[:, None]
    up = np.clip(s, 0, 1) ** 0.5
    down = np.clip(-s, 0, 1) ** 0.5
    zen, hor, gnd = (np.asarray(c, np.float64) for c in (env.zenith, env.horizon, env.ground))
    rgb = np.where(s >= 0, hor * (1 - up) + zen * up, hor * (1 - down) + gnd * down) * env.intensity
    rgb = np.broadcast_to(rgb[:, None, :], (height, width, 3))
    if env.kind == "sky":
        rgb = rgb * _sun_glow(env, elev, width)[..., None]
    return np.ascontiguousarray(rgb, dtype=np.float32)


SKY_WIDTH = 256  # a sky's map width: its glow is a few degrees wide


def _sun_glow(env: Environment, elev: np.ndarray, width: int) -> np.ndarray:
    """How much brighter the sky is near the sun (a forward-scattering lobe plus a wide aureole), per pixel of
    the lat-long map (rows at elevations `elev`); the sun's own light is a `sun` Light, not part of the map."""
    # Blender's convention: u = 0.5 - azimuth / 2pi, azimuth measured from +x towards +y
    az = (0.5 - (np.arange(width) + 0.5) / width) * 2 * np.pi
    e, a = np.meshgrid(elev, az, indexing="ij")
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1)
    sun = np.asarray(env.sun_direction, np.float64)
    cos = np.clip(d @ (sun / np.linalg.norm(sun)), -1, 1)
    angle = np.arccos(cos)
    return 1.0 + env.glow * (np.exp(-angle / 0.08) + 0.25 * np.exp(-angle / 0.6)) * (e > 0)


def envmap_image(env: Environment) -> np.ndarray:
    """The map resampled to ENVMAP_SIZE (bilinear, wrapping in azimuth), turned about z, times intensity."""
    img = read_hdr(env.path)
    h, w = ENVMAP_SIZE
    ys = np.clip((np.arange(h) + 0.5) * img.shape[0] / h - 0.5, 0, img.shape[0] - 1)
    xs = (np.arange(w) + 0.5) * img.shape[1] / w - 0.5
    y0 = np.floor(ys).astype(int)
    y1, fy = np.minimum(y0 + 1, img.shape[0] - 1), (ys - y0)[:, None, None]
    x0 = np.floor(xs).astype(int)
    fx = (xs - x0)[None, :, None]
    x0, x1 = x0 % img.shape[1], (x0 + 1) % img.shape[1]
    rows = img[y0] * (1 - fy) + img[y1] * fy
    out = rows[:, x0] * (1 - fx) + rows[:, x1] * fx
    # Turning the world by +rotation about z moves what was seen at azimuth a to a + rotation: in Blender's
    # convention (u = 0.5 - azimuth / 360) that is a shift of the columns towards smaller u.
    shift = int(round(env.rotation_deg / 360.0 * w))
    out = np.roll(out, -shift, axis=1)
    return np.ascontiguousarray(out * env.intensity, dtype=np.float32)
