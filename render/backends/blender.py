"""Blender Cycles backend: the same scene description built with the Python API (factory-empty start), both
views rendered from one build. bpy is loaded only where Blender is used: here, in its shader and world builders
(blender_shaders, blender_world), and when the .blend reader runs (scenes.worlds.blendfile, scenes.worlds.kitchen)."""

from __future__ import annotations

import dataclasses
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from clearstereo.bpymodule import BlenderMissing, bpy_module, quiet_stdout
from clearstereo.fileio import read_exr
from clearstereo.materials.spec import Material
from clearstereo.materials.surface_maps import material_maps, normal_image
from clearstereo.render.backends import MEDIUM_MAX_DEPTH, BackendUnavailable, BlenderOptions, backend, path_depth, view_seed
from clearstereo.render.backends.blender_shaders import SHADERS, Tree, volume_shader
from clearstereo.render.backends.blender_world import add_camera, add_light, add_world
from clearstereo.scenes.description.scene import Scene
from clearstereo.scenes.geometry.mesh import TriangleMesh


def import_bpy():
    try:
        return bpy_module()
    except BlenderMissing as e:
        raise BackendUnavailable(str(e)) from None


IOR_ATTRIBUTE = "clearstereo_ior"


def _volume_key(m: Material) -> str:
    """Surfaces of one medium: the same material but for the outside index (a liquid's glass-side face)."""
    return repr(dataclasses.replace(m, ext_ior=1.0))


def _with_normals(mesh: TriangleMesh) -> TriangleMesh:
    """The mesh with shading normals: a flat-shaded one gets its own vertices per face and the face normal
    (merged meshes share one normal layer, and a flat box must stay flat)."""
    if mesh.normals is not None:
        return mesh
    tri = mesh.vertices[mesh.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    return TriangleMesh(vertices=tri.reshape(-1, 3), faces=np.arange(3 * len(tri)).reshape(-1, 3), normals=np.repeat(n, 3, axis=0))


@backend("blender")
class BlenderBackend:
    name = "blender"

    def __init__(self, options: BlenderOptions | None = None):
        o = options or BlenderOptions()
        self.bpy = import_bpy()
        self.spp, self.max_depth, self.device = int(o.spp), int(o.max_depth), o.device
        self.denoise, self.adaptive, self.threads = o.denoise, o.adaptive, o.threads
        if self.device != "cpu":
            self._check_device()
        self.timings: dict[str, float] = {}

    def info(self) -> dict:
        return {
            "backend": self.name,
            "blender": self.bpy.app.version_string,
            "spp": self.spp,
            "max_depth": self.max_depth,
            "medium_max_depth": MEDIUM_MAX_DEPTH,
            "device": self.device,
            "denoise": self.denoise,
            "adaptive": self.adaptive,
        }

    # -- scene build -------------------------------------------------------------------------------------------
    def image(self, name: str, rgb: np.ndarray, colorspace: str = "Linear Rec.709"):
        """A packed float image datablock of our pixels (row 0 at v = 1), as shader trees and the world use."""
        bpy = self.bpy
        h, w = rgb.shape[:2]
        img = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
        img.colorspace_settings.name = colorspace  # before the pixels: changing it clears the buffer
        rgba = np.concatenate([rgb, np.ones((h, w, 1), np.float32)], axis=2)
        img.pixels.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())  # Blender stores rows bottom to top
        img.update()
        img.pack()  # float EXR inside the .blend, so export-blend files are self-contained
        return img

    def _material(self, key: str, m: Material, ior_attribute: str | None = None):
        mat = self.bpy.data.materials.new(key)
        mat.node_tree.nodes.clear()
        tree = Tree(self, key, mat.node_tree)
        out = tree.new("ShaderNodeOutputMaterial")
        bsdf = SHADERS[m.kind](tree, m, ior_attribute)
        if m.bump_map is not None and "Normal" in bsdf.inputs:  # tangent space from the UVs, as Mitsuba's normalmap
            nmap = tree.new("ShaderNodeNormalMap")
            nmap.space, nmap.uv_map = "TANGENT", "UVMap"
            tree.image_into(nmap.inputs["Color"], "normal", normal_image(m.bump_map), colorspace="Non-Color")
            tree.link(nmap.outputs["Normal"], bsdf.inputs["Normal"])
        tree.link(tree.covered(bsdf.outputs[0], m), out.inputs["Surface"])
        if m.medium is not None:
            tree.link(volume_shader(tree, m.medium), out.inputs["Volume"])
        return mat

    def _mesh_object(self, name: str, mesh: TriangleMesh, mat):
        bpy = self.bpy
        me = bpy.data.meshes.new(name)
        me.from_pydata(mesh.vertices.astype(np.float32).tolist(), [], mesh.faces.tolist())
        if mesh.uvs is not None:
            uv = me.uv_layers.new(name="UVMap")
            uv.data.foreach_set("uv", mesh.uvs[mesh.faces].astype(np.float32).ravel())
        if mesh.normals is not None:
            me.polygons.foreach_set("use_smooth", np.ones(len(mesh.faces), dtype=bool))
            me.normals_split_custom_set_from_vertices(mesh.normals.astype(np.float32).tolist())
        me.materials.append(mat)
        me.update()
        obj = bpy.data.objects.new(name, me)  # identity transform: vertices are already in world space
        bpy.context.scene.collection.objects.link(obj)
        return obj

    def _volume_object(self, name: str, members: list[tuple[TriangleMesh, Material]]):
        """The surfaces of one medium as one object and one shader. Cycles' volume stack leaves a volume only
        through the object and shader it entered by: a liquid entered through its free surface and left through
        its glass-side face (two objects, two indices) would otherwise stay 'inside' the milk. Each face's
        relative index comes from a face attribute."""
        m = members[0][1]
        parts = [_with_normals(me) for me, _ in members]
        offsets = np.cumsum([0] + [len(me.vertices) for me in parts[:-1]])
        mesh = TriangleMesh(
            vertices=np.concatenate([me.vertices for me in parts]),
            faces=np.concatenate([me.faces + off for me, off in zip(parts, offsets)]),
            normals=np.concatenate([me.normals for me in parts]),
        )
        obj = self._mesh_object(name, mesh, self._material(name, m, ior_attribute=IOR_ATTRIBUTE))
        ior = np.concatenate([np.full(len(me.faces), mt.ior / mt.ext_ior, np.float32) for me, mt in members])
        obj.data.attributes.new(IOR_ATTRIBUTE, "FLOAT", "FACE").data.foreach_set("value", ior)
        obj["clearstereo_family"] = "volume"
        obj["clearstereo_transparent"] = m.transparent
        return obj

    def build(self, scene: Scene, meshes: list[TriangleMesh]) -> dict:
        """A fresh Blender scene for `scene`; returns the camera objects."""
        bpy = self.bpy
        from clearstereo.scenes.worlds.blendfile import WORLD_FAMILIES, open_blend, world_file

        blend = world_file(scene)
        if blend is not None:  # the user's .blend as it is (its materials, lights and world), ours added to it
            open_blend(bpy, Path(blend))
            for layer in bpy.context.scene.view_layers:
                layer.use = layer == bpy.context.view_layer
        else:
            with quiet_stdout():
                bpy.ops.wm.read_factory_settings(use_empty=True)
        bs = bpy.context.scene
        volumes: dict[str, list] = {}
        made: dict = {}  # our materials by key (a user's file may hold materials of any name)
        shown = [
            (k, obj, mesh)
            for k, (obj, mesh) in enumerate(zip(scene.objects, meshes))
            if len(mesh.faces) and not (blend is not None and obj.family in WORLD_FAMILIES)
        ]
        with material_maps(scene.materials[obj.material] for _, obj, _ in shown):
            for k, obj, mesh in shown:
                key, m = obj.material, scene.materials[obj.material]
                if m.medium is not None:
                    volumes.setdefault(_volume_key(m), []).append((key, mesh))
                    continue
                mat = made.get(key) or made.setdefault(key, self._material(key, m))
                o = self._mesh_object(f"{k:05d}_{obj.name}", mesh, mat)
                o["clearstereo_family"] = obj.family
                o["clearstereo_transparent"] = m.transparent
            for g, members in enumerate(volumes.values()):
                self._volume_object(f"volume{g:03d}", [(mesh, scene.materials[key]) for key, mesh in members])
        if blend is None:  # a .blend world's lights and world are the file's own (scene.lights converts them)
            for k, light in enumerate(scene.lights):
                add_light(self.bpy, f"lamp{k:03d}", light)
            bs.world = add_world(self, scene)
        cams = {v: add_camera(self.bpy, scene, v) for v in ("left", "right")}
        r = bs.render
        r.engine = "CYCLES"
        r.use_compositing = r.use_sequencer = r.use_motion_blur = False
        r.resolution_x, r.resolution_y, r.resolution_percentage = scene.rig.width, scene.rig.height, 100
        r.film_transparent = False
        if self.threads:
            r.threads_mode, r.threads = "FIXED", int(self.threads)
        c = bs.cycles
        c.samples = self.spp
        c.use_adaptive_sampling = self.adaptive
        c.use_denoising = self.denoise
        if self.denoise:  # the same filter and guides as the Mitsuba backend's --denoise
            c.denoiser, c.denoising_input_passes = "OPENIMAGEDENOISE", "RGB_ALBEDO_NORMAL"
        # Blender's defaults (and many pipelines) cut transmission paths too short for nested glass.
        # Scattering media need volume bounces, many (MEDIUM_MAX_DEPTH); other scenes keep 0 and their images.
        depth = path_depth(self.max_depth, scene.has_media)
        c.max_bounces = c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = depth
        c.transparent_max_bounces = depth
        c.volume_bounces = depth if scene.has_media else 0
        c.blur_glossy = 0.0  # no blurring of sharp reflections/refractions ("Filter Glossy" in the UI)
        c.caustics_reflective = c.caustics_refractive = True
        c.pixel_filter_type, c.filter_width = "BOX", 1.0  # as Mitsuba's box filter: the pixel's own area
        c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
        self._set_device(c)
        bs.view_settings.view_transform = "Standard"
        bs.view_settings.look = "None"
        im = r.image_settings
        im.file_format, im.color_depth, im.exr_codec = "OPEN_EXR", "32", "ZIP"
        return cams

    def _check_device(self) -> None:
        """A GPU device that is not there is an error, never a silent CPU render recorded as GPU."""
        prefs = self.bpy.context.preferences.addons["cycles"].preferences
        try:
            prefs.compute_device_type = self.device.upper()
        except TypeError:
            raise BackendUnavailable(f"--device {self.device}: this Blender build has no {self.device.upper()} support") from None
        with quiet_stdout(stderr=True):  # "CUEW/HIPEW initialization failed" on a machine without those libraries
            prefs.get_devices()
        if not any(d.type == self.device.upper() for d in prefs.devices):
            raise BackendUnavailable(f"--device {self.device}: Cycles finds no {self.device.upper()} device here (use --device cpu)")

    def _set_device(self, c) -> None:
        if self.device == "cpu":
            c.device = "CPU"
            return
        prefs = self.bpy.context.preferences.addons["cycles"].preferences
        prefs.compute_device_type = self.device.upper()  # CUDA | OPTIX
        with quiet_stdout(stderr=True):
            prefs.get_devices()
        for d in prefs.devices:
            d.use = d.type == self.device.upper()
        c.device = "GPU"

    def _render_view(self, cam, path: Path) -> np.ndarray:
        bs = self.bpy.context.scene
        bs.camera = cam
        bs.render.filepath = str(path)
        with quiet_stdout(stderr=True):  # Cycles' warnings go to stderr; its errors raise
            self.bpy.ops.render.render(write_still=True)
        ch = read_exr(path)
        for key in ("RGBA", "RGB"):  # OpenEXR's Python API groups R, G, B(, A) into one array
            if key in ch:
                return np.ascontiguousarray(ch[key][..., :3], dtype=np.float32)
        return np.stack([ch["R"], ch["G"], ch["B"]], axis=-1).astype(np.float32)

    def render(self, scene: Scene, meshes: list[TriangleMesh], seed: int = 0) -> dict[str, np.ndarray]:
        t0 = time.perf_counter()
        with quiet_stdout(stderr=True):  # Cycles warns of GPU libraries it does not find when it sets up its denoiser
            cams = self.build(scene, meshes)  # built once, rendered from both cameras
        t1 = time.perf_counter()
        out = {}
        with tempfile.TemporaryDirectory(prefix="clearstereo-blender-") as tmp:
            for k, view in enumerate(("left", "right")):
                self.bpy.context.scene.cycles.seed = view_seed(seed, k) % 2**31
                out[view] = self._render_view(cams[view], Path(tmp) / f"{view}.exr")
        self.timings = {"scene_build_s": t1 - t0, "render_views_s": time.perf_counter() - t1}
        return out

    @staticmethod
    def kinds() -> tuple[str, ...]:
        """The material kinds this backend has a handler for (blender_shaders.SHADERS)."""
        return tuple(SHADERS)

    def depth_pass(self, scene: Scene, meshes: list[TriangleMesh], view: str, hide_transparent: bool = False) -> np.ndarray:
        """Cycles' own planar depth at pixel centres: one sample, a tiny filter, no bounces, diffuse override
        (glass then reports its surface). Missed pixels are 0."""
        bpy = self.bpy
        cams = self.build(scene, meshes)
        bs = bpy.context.scene
        c = bs.cycles
        c.samples, c.use_adaptive_sampling, c.use_denoising = 1, False, False
        c.pixel_filter_type, c.filter_width = "BOX", 0.01
        c.max_bounces = 0
        layer = bs.view_layers[0]
        layer.use_pass_z = True
        override = bpy.data.materials.new("depth_override")
        layer.material_override = override
        for o in bs.objects:
            if hide_transparent and o.get("clearstereo_transparent"):
                o.hide_render = True
        im = bs.render.image_settings
        im.media_type = "MULTI_LAYER_IMAGE"  # Blender 5: before the file format
        im.file_format, im.color_depth = "OPEN_EXR_MULTILAYER", "32"
        with tempfile.TemporaryDirectory(prefix="clearstereo-depth-") as tmp:
            path = Path(tmp) / "depth.exr"
            bs.camera = cams[view]
            bs.render.filepath = str(path)
            with quiet_stdout():
                bpy.ops.render.render(write_still=True)
            import OpenEXR

            with OpenEXR.File(str(path)) as f:
                for part in f.parts:
                    for name, ch in part.channels.items():
                        if name.endswith("Depth.Z") or name.endswith(".Z") or name == "Z":
                            z = np.array(ch.pixels, dtype=np.float64)
                            return np.where(z > 1e9, 0.0, z)
        raise RuntimeError("Cycles wrote no depth channel")

    def export_blend(self, scene: Scene, meshes: list[TriangleMesh], path: str | os.PathLike) -> None:
        """Save the built scene (both cameras, materials with packed textures, lights) as a .blend file."""
        cams = self.build(scene, meshes)
        self.bpy.context.scene.camera = cams["left"]
        with quiet_stdout():
            self.bpy.ops.wm.save_as_mainfile(filepath=str(Path(path).resolve()), compress=True)
