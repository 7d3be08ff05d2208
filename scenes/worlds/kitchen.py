"""A demo kitchen built with bpy: a user's world to try the `blend` preset on.

    python -m clearstereo.scenes.worlds.kitchen kitchen.blend

Walls (the back one with a glazed window), a tiled floor, a counter with a marble top and a steel tap, a wall
cupboard with two glass doors and jars on its shelf (an array modifier), a wooden table, two lamps, a sun through
the window and a pale sky. Every material is a Principled BSDF with constant inputs or an image texture packed in
the file, so both renderers draw it as Cycles does. World: z up, the floor at z = 0, metres.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

SIZE = (4.0, 3.5, 2.6)  # room width (x), depth (y), height (z)


def _noise(rng: np.random.Generator, n: int, octaves: int = 5) -> np.ndarray:
    """Tileable value noise in [0, 1] (sums of upsampled random grids)."""
    out = np.zeros((n, n))
    for k in range(octaves):
        cells = 4 * 2**k
        g = rng.random((cells, cells))
        idx = np.arange(n) * cells / n
        i0 = np.floor(idx).astype(int)
        f = idx - i0
        i1 = (i0 + 1) % cells
        rows = g[i0][:, i0] * (1 - f)[None, :] + g[i0][:, i1] * f[None, :]
        rows2 = g[i1][:, i0] * (1 - f)[None, :] + g[i1][:, i1] * f[None, :]
        out += (rows * (1 - f)[:, None] + rows2 * f[:, None]) / 2**k
    return (out - out.min()) / (out.max() - out.min())


def textures(seed: int = 0) -> dict[str, np.ndarray]:
    """The kitchen's images (H, W, 3) uint8 sRGB: floor tiles, marble, wood."""
    rng = np.random.default_rng(seed)
    n = 512
    y, x = np.mgrid[0:n, 0:n] / n
    grout = (np.minimum(np.abs((x * 4) % 1 - 0.5), np.abs((y * 4) % 1 - 0.5)) > 0.48).astype(float)
    tone = 0.75 + 0.1 * _noise(rng, n) + 0.05 * rng.random((4, 4))[(y * 4).astype(int) % 4, (x * 4).astype(int) % 4]
    tiles = np.stack([tone * 0.95, tone * 0.9, tone * 0.82], -1) * (1 - grout[..., None]) + grout[..., None] * 0.35
    veins = np.abs(np.sin(8 * x + 6 * _noise(rng, n))) ** 0.2
    marble = np.stack([0.9 * veins, 0.88 * veins, 0.85 * veins], -1) * 0.8
    grain = 0.5 + 0.5 * np.sin(60 * y + 8 * _noise(rng, n, 4))
    wood = np.stack([0.45 + 0.15 * grain, 0.28 + 0.1 * grain, 0.14 + 0.05 * grain], -1)
    return {k: (np.clip(v, 0, 1) * 255).astype(np.uint8) for k, v in {"tiles": tiles, "marble": marble, "wood": wood}.items()}


class _Kitchen:
    """Builds the kitchen into the current (empty) Blender file."""

    def __init__(self, bpy, seed: int):
        self.bpy, self.scene = bpy, bpy.context.scene
        tex = textures(seed)
        p = self.principled
        self.mats = {
            "floor_tiles": p("floor_tiles", rough=0.6, image=tex["tiles"]),
            "plaster": p("plaster", (0.5, 0.46, 0.4), rough=0.9),
            "cabinet_paint": p("cabinet_paint", (0.2, 0.3, 0.27), rough=0.45),
            "marble_top": p("marble_top", rough=0.25, image=tex["marble"]),
            "oak": p("oak", rough=0.55, image=tex["wood"]),
            "steel": p("steel", (0.85, 0.85, 0.85), rough=0.2, metallic=1.0),
            "door_glass": p("door_glass", (1.0, 1.0, 1.0), rough=0.0, transmission=1.0),
            "window_glass": p("window_glass", (0.97, 0.99, 0.98), rough=0.0, transmission=1.0),
            "jar_glass": p("jar_glass", (0.95, 0.98, 1.0), rough=0.0, transmission=1.0),
        }

    def principled(self, name, colour=(0.8, 0.8, 0.8), rough=0.5, metallic=0.0, transmission=0.0, image=None):
        """A Principled BSDF of constants, its base colour from `image` (packed into the file) if given."""
        m = self.bpy.data.materials.new(name)
        nt = m.node_tree
        b = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
        b.inputs["Base Color"].default_value = (*colour, 1.0)
        b.inputs["Roughness"].default_value = rough
        b.inputs["Metallic"].default_value = metallic
        b.inputs["Transmission Weight"].default_value = transmission
        if image is not None:
            h, w = image.shape[:2]
            img = self.bpy.data.images.new(name, w, h)
            rgba = np.concatenate([image / 255.0, np.ones((h, w, 1))], -1)[::-1].astype(np.float32)
            img.pixels.foreach_set(rgba.ravel())
            img.file_format = "PNG"
            img.pack()
            tex = nt.nodes.new("ShaderNodeTexImage")
            tex.image = img
            nt.links.new(tex.outputs["Color"], b.inputs["Base Color"])
        return m

    def box(self, name, lo, hi, material, tile=0.5):
        """An axis-aligned box from corner lo to corner hi, UVs in metres over `tile` (square texels)."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        c = np.array([[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])])
        faces = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
        me = self.bpy.data.meshes.new(name)
        me.from_pydata(c.tolist(), [], faces)
        uv = me.uv_layers.new(name="UVMap")
        for poly in me.polygons:
            axis = int(np.argmax(np.abs(poly.normal)))
            a, b = [k for k in range(3) if k != axis]
            for li in poly.loop_indices:
                v = c[me.loops[li].vertex_index]
                uv.data[li].uv = (v[a] / tile, v[b] / tile)
        me.materials.append(self.mats[material])
        ob = self.bpy.data.objects.new(name, me)
        self.scene.collection.objects.link(ob)
        return ob

    def room(self) -> None:
        """Floor, ceiling and walls, the back one around a glazed window opening (x 0.4..1.6, z 1.0..2.1)."""
        w, d, h = SIZE
        x0, x1, y0, y1, t = -w / 2, w / 2, -d / 2, d / 2, 0.1
        box = self.box
        box("floor", (x0, y0, -0.05), (x1, y1, 0.0), "floor_tiles", tile=1.2)
        box("ceiling", (x0, y0, h), (x1, y1, h + 0.05), "plaster")
        box("wall_left", (x0 - t, y0, 0), (x0, y1, h), "plaster")
        box("wall_right", (x1, y0, 0), (x1 + t, y1, h), "plaster")
        box("wall_front", (x0, y0 - t, 0), (x1, y0, h), "plaster")
        wx0, wx1, wz0, wz1 = 0.4, 1.6, 1.0, 2.1
        box("wall_back_left", (x0, y1, 0), (wx0, y1 + t, h), "plaster")
        box("wall_back_right", (wx1, y1, 0), (x1, y1 + t, h), "plaster")
        box("wall_back_below", (wx0, y1, 0), (wx1, y1 + t, wz0), "plaster")
        box("wall_back_above", (wx0, y1, wz1), (wx1, y1 + t, h), "plaster")
        box("window", (wx0, y1 + 0.045, wz0), (wx1, y1 + 0.051, wz1), "window_glass")

    def counter_and_cupboard(self) -> None:
        """The counter along the back wall with a steel tap; above it a cupboard with glass doors and a row of
        jars on its shelf (one jar and an array modifier)."""
        bpy, box = self.bpy, self.box
        y1 = SIZE[1] / 2
        cx0, cx1, cy0 = -1.9, 0.3, y1 - 0.62
        box("counter_base", (cx0, cy0 + 0.04, 0.0), (cx1, y1, 0.86), "cabinet_paint")
        box("counter_top", (cx0, cy0, 0.86), (cx1, y1, 0.9), "marble_top", tile=0.8)
        box("tap_post", (-0.52, y1 - 0.1, 0.9), (-0.48, y1 - 0.06, 1.15), "steel")
        box("tap_spout", (-0.52, y1 - 0.3, 1.11), (-0.48, y1 - 0.06, 1.15), "steel")
        uy0, uz0, uz1 = y1 - 0.35, 1.45, 2.15
        box("cupboard_left", (cx0, uy0, uz0), (cx0 + 0.02, y1, uz1), "cabinet_paint")
        box("cupboard_right", (cx1 - 0.02, uy0, uz0), (cx1, y1, uz1), "cabinet_paint")
        box("cupboard_bottom", (cx0, uy0, uz0), (cx1, y1, uz0 + 0.02), "cabinet_paint")
        box("cupboard_top", (cx0, uy0, uz1 - 0.02), (cx1, y1, uz1), "cabinet_paint")
        box("cupboard_shelf", (cx0 + 0.02, uy0 + 0.02, 1.8), (cx1 - 0.02, y1, 1.82), "cabinet_paint")
        mid = (cx0 + cx1) / 2
        box("cupboard_door_left", (cx0 + 0.02, uy0 - 0.012, uz0 + 0.02), (mid - 0.002, uy0 - 0.006, uz1 - 0.02), "door_glass")
        box("cupboard_door_right", (mid + 0.002, uy0 - 0.012, uz0 + 0.02), (cx1 - 0.02, uy0 - 0.006, uz1 - 0.02), "door_glass")
        bpy.ops.mesh.primitive_cylinder_add(radius=0.05, depth=0.16, vertices=48, location=(cx0 + 0.25, y1 - 0.18, 1.8201 + 0.08))
        jar = bpy.context.active_object
        jar.name = "jars"
        jar.data.materials.append(self.mats["jar_glass"])
        arr = jar.modifiers.new("row", "ARRAY")
        arr.count, arr.relative_offset_displace = 5, (3.5, 0.0, 0.0)

    def table(self) -> None:
        tx, ty, tw, td, th = -0.3, -0.4, 1.2, 0.8, 0.76
        self.box("table_top", (tx - tw / 2, ty - td / 2, th - 0.04), (tx + tw / 2, ty + td / 2, th), "oak", tile=1.0)
        for sx in (-1, 1):
            for sy in (-1, 1):
                lx, ly = tx + sx * (tw / 2 - 0.06), ty + sy * (td / 2 - 0.06)
                self.box(f"table_leg_{sx:+d}{sy:+d}", (lx - 0.03, ly - 0.03, 0.0), (lx + 0.03, ly + 0.03, th - 0.04), "oak")

    def light_and_camera(self) -> None:
        """Two lamps under the ceiling (radius 0: hard shadows, as Mitsuba draws them), a sun through the window,
        a pale sky, and a camera looking at the counter (for `world.cameras`)."""
        bpy, scene = self.bpy, self.scene
        for k, (lx, ly) in enumerate(((-0.8, 0.6), (0.2, -0.6))):
            lamp = bpy.data.lights.new(f"lamp{k}", "POINT")
            lamp.energy, lamp.shadow_soft_size, lamp.color = 90.0, 0.0, (1.0, 0.9, 0.78)
            ob = bpy.data.objects.new(f"lamp{k}", lamp)
            ob.location = (lx, ly, SIZE[2] - 0.3)
            scene.collection.objects.link(ob)
        sun = bpy.data.lights.new("sun", "SUN")
        sun.energy, sun.angle = 3.0, 0.0
        ob = bpy.data.objects.new("sun", sun)
        ob.rotation_euler = (math.radians(-50), 0.0, math.radians(10))  # shining in through the window (-y, down)
        scene.collection.objects.link(ob)
        world = bpy.data.worlds.new("sky")
        bg = next(n for n in world.node_tree.nodes if n.bl_idname == "ShaderNodeBackground")
        bg.inputs["Color"].default_value = (0.55, 0.68, 0.9, 1.0)
        bg.inputs["Strength"].default_value = 0.6
        scene.world = world
        cam = bpy.data.objects.new("counter_view", bpy.data.cameras.new("counter_view"))
        cam.data.lens = 24.0
        cam.location, cam.rotation_euler = (-0.6, 0.2, 1.35), (math.radians(62), 0.0, math.radians(-10))
        scene.collection.objects.link(cam)
        scene.camera = cam


def build_kitchen(path: str | Path, seed: int = 0) -> Path:
    """Write the demo kitchen to `path` (a .blend, images packed)."""
    from clearstereo.bpymodule import bpy_module, quiet_stdout

    bpy = bpy_module()
    with quiet_stdout():
        bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.unit_settings.system, bpy.context.scene.unit_settings.scale_length = "METRIC", 1.0
    k = _Kitchen(bpy, seed)
    k.room()
    k.counter_and_cupboard()
    k.table()
    k.light_and_camera()
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    with quiet_stdout():
        bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    return path


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(prog="python -m clearstereo.scenes.worlds.kitchen", description="Write the demo kitchen .blend.")
    p.add_argument("out", help="the .blend file to write")
    p.add_argument("--seed", type=int, default=0, help="seed of its textures (default 0)")
    args = p.parse_args(argv)
    print(build_kitchen(args.out, args.seed))


if __name__ == "__main__":
    main()
