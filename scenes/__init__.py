"""Renderer-independent scene description and seeded procedural samplers. No renderer is imported here;
the .blend reader (blendfile) and the demo kitchen (kitchen) load bpy when called (clearstereo.bpymodule)."""
