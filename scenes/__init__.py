"""Renderer-independent scenes, in four layers that import only downwards (tests/test_architecture.py):
`geometry` (meshes, shapes), `description` (the scene, its config and presets, the family registry), `samplers`
(the seeded layouts and everything they draw) and `worlds` (the user's glTF assets and .blend rooms). No
renderer is imported here; the .blend reader (worlds.blendfile) and the demo kitchen (worlds.kitchen) load bpy
when called (clearstereo.bpymodule).

This package is the catalog above its layers: importing any part of it first imports, here, the modules of the
upper layers that register themselves with the lower ones (families, layouts, the shapes read from a user's
files, a world's checks), so a lower layer names nothing above it and every process, a spawned worker's
included, holds the same registries.
"""

from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.samplers import everyday, layouts, objects, room, shaped, validate, vessels
from clearstereo.scenes.worlds import assets, blendfile, blendroom

# The modules whose samplers are families, in the order FAMILIES lists them.
FAMILIES.seal(tuple(m.__name__ for m in (objects, vessels, everyday, shaped, assets)))
del FAMILIES, everyday, layouts, objects, room, shaped, validate, vessels, assets, blendfile, blendroom
