"""What surrounds the Blender backend's objects: lamps, the two cameras of the rig and the world background,
built with the same axes and units as the Mitsuba backend's."""

from __future__ import annotations

import math

import numpy as np

from clearstereo.render.backends import CLIP_FAR, CLIP_NEAR, require_square_pixels, spot_up
from clearstereo.render.backends.environment import environment_image
from clearstereo.scenes.description.scene import Light, Scene, look_at

SENSOR_WIDTH_MM = 36.0
# Blender cameras look down -z with +y up; ours use OpenCV axes (x right, y down, z forward).
_CV_TO_BLENDER = np.diag([1.0, -1.0, -1.0, 1.0])


def camera_intrinsics(rig) -> dict:
    """Lens, sensor and shift reproducing fx, cx, cy exactly (shifts are in units of the sensor width)."""
    require_square_pixels(rig, "Blender")
    return {
        "sensor_fit": "HORIZONTAL",
        "sensor_width": SENSOR_WIDTH_MM,
        "lens": rig.fx * SENSOR_WIDTH_MM / rig.width,
        "shift_x": (rig.width / 2 - rig.cx) / rig.width,
        "shift_y": (rig.cy - rig.height / 2) / rig.width,
    }


# Cycles' point and spot power (W) for a radiant intensity of 1 W/sr: 4 pi (measured against Mitsuba and the
# closed-form irradiance in tests/backends/test_lights.py).
POINT_WATTS_PER_W_SR = 4 * math.pi


def add_light(bpy, name: str, light: Light):
    """A point, spot or sun lamp of zero size (hard shadows, as Mitsuba's delta lights)."""
    from mathutils import Matrix

    data = bpy.data.lights.new(name, type=light.kind.upper())
    peak = max(light.color)
    data.color = tuple(c / peak for c in light.color) if peak > 0 else (1.0, 1.0, 1.0)
    if light.kind == "sun":
        data.energy, data.angle = peak, 0.0  # strength = irradiance in W/m^2
    else:
        data.energy = peak * POINT_WATTS_PER_W_SR  # intensity -> Cycles' power
        data.shadow_soft_size = 0.0
        data.use_soft_falloff = False
    if light.kind == "spot":
        data.spot_size, data.spot_blend = 2 * math.radians(light.cone_deg), 0.0
    obj = bpy.data.objects.new(name, data)
    # Posed as a camera looking along the light (OpenCV axes), turned to Blender's: lamps shine along -z.
    pos, d = np.asarray(light.position, np.float64), np.asarray(light.direction, np.float64)
    obj.matrix_world = Matrix((np.asarray(look_at(pos, pos + d, spot_up(d))) @ _CV_TO_BLENDER).tolist())
    bpy.context.scene.collection.objects.link(obj)
    return obj


def add_camera(bpy, scene: Scene, view: str):
    """One view of the rig with its exact intrinsics (camera_intrinsics)."""
    cam = bpy.data.cameras.new(f"camera_{view}")
    for k, v in camera_intrinsics(scene.rig).items():
        setattr(cam, k, v)
    cam.clip_start, cam.clip_end = CLIP_NEAR, CLIP_FAR
    obj = bpy.data.objects.new(f"camera_{view}", cam)
    from mathutils import Matrix

    obj.matrix_world = Matrix((scene.rig.camera_to_world(view) @ _CV_TO_BLENDER).tolist())
    bpy.context.scene.collection.objects.link(obj)
    return obj


def add_world(backend, scene: Scene):
    """The environment as the world background (a constant colour or our equirectangular image)."""
    bpy = backend.bpy
    world = bpy.data.worlds.new("environment")
    nodes, links = world.node_tree.nodes, world.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputWorld")
    bg = nodes.new("ShaderNodeBackground")
    env = scene.environment
    if env.kind == "constant":
        bg.inputs["Color"].default_value = (*(np.asarray(env.color) * env.intensity), 1.0)
    else:
        tex = nodes.new("ShaderNodeTexEnvironment")
        tex.image = backend.image("environment", environment_image(env))  # row 0 = up, as Blender's equirect
        links.new(tex.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 1.0
    links.new(bg.outputs["Background"], out.inputs["Surface"])
    return world
