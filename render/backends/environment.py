"""Distant lighting shared by the backends: the sky gradient as a latitude-longitude image."""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.scene import Environment


def environment_image(env: Environment, width: int = 128, height: int = 64) -> np.ndarray:
    """(height, width, 3) float32 linear radiance; row 0 looks straight up (world +z), the last row down.
    The gradient depends on elevation only, so the azimuth convention of a backend does not matter."""
    elev = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi
    s = np.sin(elev)[:, None]
    up = np.clip(s, 0, 1) ** 0.5
    down = np.clip(-s, 0, 1) ** 0.5
    zen, hor, gnd = (np.asarray(c, np.float64) for c in (env.zenith, env.horizon, env.ground))
    rgb = np.where(s >= 0, hor * (1 - up) + zen * up, hor * (1 - down) + gnd * down) * env.intensity
    return np.ascontiguousarray(np.broadcast_to(rgb[:, None, :], (height, width, 3)), dtype=np.float32)
