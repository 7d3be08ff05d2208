"""Named random streams, derived by key and never by mutating a caller's SeedSequence.

A sample's randomness comes from one SeedSequence of (dataset seed, sample index). Each consumer takes its own
child by key, `stream(seed, NAME, ...)` = SeedSequence(entropy, spawn_key=(*seed.spawn_key, NAME, ...)): the same
children `seed.spawn()` would hand out on a fresh sequence, so files made before this module stay identical, but a
second call with the same arguments returns the same stream (spawn() would count on and return others).
"""

from __future__ import annotations

import numpy as np

# A scene's streams (children of the sample seed): what each one draws.
CAMERA, OBJECTS, MATERIALS, LIGHTS = 0, 1, 2, 3  # the layout's four
SENSOR = 4  # the optional sensor model's parameters
ILLUMINATION = 5  # illumination k >= 1: (ILLUMINATION, k)
EXPOSURE = 6  # a metered exposure's offset in EV
KEY_LIGHT = 7  # the room's dominant light
LAMP_SIZE = 8  # the sizes of lamps made fixtures (scenes.samplers.fixtures)

# A render's streams (children of the render seed) per view k (0 left, 1 right). The renderers' own sampler
# seeds stay render_seed * 2 + k, as images were made before this module.
SENSOR_NOISE, GUIDES = 1, 2


def stream(seed: np.random.SeedSequence | int, *key: int) -> np.random.SeedSequence:
    """The child of `seed` at `key` (an int seed counts as SeedSequence(seed))."""
    if not isinstance(seed, np.random.SeedSequence):
        seed = np.random.SeedSequence(int(seed))
    return np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, *(int(k) for k in key)), pool_size=seed.pool_size)


def rng(seed: np.random.SeedSequence | int, *key: int) -> np.random.Generator:
    """A Generator on `stream(seed, *key)`."""
    return np.random.default_rng(stream(seed, *key))


def uint32(seed: np.random.SeedSequence | int, *key: int) -> int:
    """One 32-bit integer of `stream(seed, *key)`: a seed for a renderer that takes an int."""
    return int(stream(seed, *key).generate_state(1)[0])
