"""Renderer-independent scenes, in four layers that import only downwards (tests/test_architecture.py):
`geometry` (meshes, shapes), `description` (the scene, its config and presets, the family registry), `samplers`
(the seeded layouts and everything they draw) and `worlds` (the user's glTF assets and .blend rooms). No
renderer is imported here; the .blend reader (worlds.blendfile) and the demo kitchen (worlds.kitchen) load bpy
when called (clearstereo.bpymodule)."""
