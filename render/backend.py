"""The one interface every image renderer implements, and the registry of backends."""
from __future__ import annotations

from typing import Protocol

import numpy as np

from scenes.mesh import TriangleMesh
from scenes.scene import Scene


class Backend(Protocol):
    name: str

    def render(self, scene: Scene, meshes: list[TriangleMesh], seed: int) -> dict[str, np.ndarray]:
        """Linear RGB float32 (H, W, 3) images for 'left' and 'right', from one scene build."""

    def info(self) -> dict:
        """Versions and settings recorded in each sample's meta.json."""


class BackendUnavailable(RuntimeError):
    """A renderer is not installed or cannot run here; the message says how to get it."""


def make_backend(name: str, **options) -> Backend:
    if name == "mitsuba":
        from render.mitsuba_backend import MitsubaBackend

        return MitsubaBackend(**options)
    if name == "blender":
        from render.blender_backend import BlenderBackend

        return BlenderBackend(**options)
    raise ValueError(f"backend: unknown {name!r} (available: mitsuba, blender)")
