"""A user's `.blend` file as a world: the triangles Cycles renders, read from Blender's own evaluation.

The file is opened with bpy and "rendered" once by a tiny render engine of ours, whose `render(depsgraph)`
receives the depsgraph Cycles would get: evaluated for final render (modifiers' render settings, subdivision
render levels, particle render counts, collections and objects hidden for render left out), with linked
duplicates, collection instances, geometry-node and particle instances, and curves and text already meshes.
Each evaluated mesh is triangulated (Blender's own loop triangles) and moved to world space by its instance
matrix, then to metres by the scene's unit scale. The triangles are grouped by material; these groups are the
ground truth's geometry and what the Mitsuba backend draws, while the Blender backend renders the file itself.

Also read: each material's node tree and the world's (plain dicts for `materials.blendmat`), lights, cameras,
and what the camera cannot see: objects not visible to camera rays or in an Indirect Only collection of the
view layer (left out of the labels), holdouts, by the object's flag or its view-layer collection's (kept in the
labels; Mitsuba refuses them). Read once per process and file.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from clearstereo.bpymodule import bpy_module, quiet_stdout
from clearstereo.fileio import atomic_write
from clearstereo.scenes.geometry.mesh import TriangleMesh, concat_meshes
from clearstereo.scenes.geometry.shapes import shape_builder
from clearstereo.scenes.worlds.blenddata import camera_record, light_record, node_tree, sequence_image

NO_MATERIAL = "(none)"  # triangles without a material: Cycles shades them a plain grey diffuse
BLEND_SUFFIX = ".blend"
ENGINE = "CLEARSTEREO_DEPSGRAPH"
# Scene objects that stand for the file's own triangles and lights: the Blender backend renders the file instead
WORLD_FAMILIES = ("world", "world_light")


class BlendError(ValueError):
    """A .blend that cannot be used (missing, unreadable, no triangles): one line naming the file."""


@dataclass
class BlendWorld:
    path: Path
    sha256: str  # of the file's bytes (16 hex digits)
    unit_scale: float  # metres per Blender unit (scene.unit_settings.scale_length)
    groups: dict[str, TriangleMesh]  # material name -> world-space triangles in metres
    materials: dict[str, dict]  # material name -> its node tree (see scenes.worlds.blenddata.node_tree)
    world: dict | None  # the world's node tree
    lights: list[dict] = field(default_factory=list)
    cameras: dict[str, dict] = field(default_factory=dict)
    camera_invisible: list[str] = field(default_factory=list)  # objects camera rays pass through
    holdout: list[str] = field(default_factory=list)

    @property
    def triangles(self) -> int:
        return sum(len(m.faces) for m in self.groups.values())


def _mesh_triangles(ob, me) -> tuple[np.ndarray, ...]:
    """(corner positions (3n, 3), corner normals (3n, 3), corner uvs (3n, 2) or None, per-triangle material
    names) of an evaluated mesh, in the object's space."""
    n = len(me.loop_triangles)
    verts = np.empty(n * 3, np.int32)
    loops = np.empty(n * 3, np.int32)
    mat_index = np.empty(n, np.int32)
    me.loop_triangles.foreach_get("vertices", verts)
    me.loop_triangles.foreach_get("loops", loops)
    me.loop_triangles.foreach_get("material_index", mat_index)
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    normals = np.empty(len(me.loops) * 3, np.float32)
    me.corner_normals.foreach_get("vector", normals)
    uvs = None
    layer = next((lay for lay in me.uv_layers if lay.active_render), None)
    if layer is not None:
        uv = np.empty(len(me.loops) * 2, np.float32)
        layer.uv.foreach_get("vector", uv)
        uvs = uv.reshape(-1, 2)[loops].astype(np.float64)
    slots = [s.material for s in ob.material_slots] or list(me.materials)
    names = np.array([NO_MATERIAL if m is None else m.original.name for m in slots] or [NO_MATERIAL], dtype=object)
    mat_names = names[np.clip(mat_index, 0, len(names) - 1)]
    return co.reshape(-1, 3)[verts].astype(np.float64), normals.reshape(-1, 3)[loops].astype(np.float64), uvs, mat_names


def _collect(bpy, depsgraph, out: dict) -> None:
    scale = float(depsgraph.scene.unit_settings.scale_length)
    parts: dict[str, list[TriangleMesh]] = {}
    lights, invisible, holdout = [], set(), set()
    layer = depsgraph.view_layer
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type == "LIGHT":
            lights.append(light_record(ob, inst.matrix_world, scale))
            continue
        if ob.type != "MESH" or not inst.show_self:  # curves and text arrive as MESH instances of their own
            continue
        # the view layer's collection flags, of the instancer for instances (as Cycles reads them)
        owner = (inst.parent if inst.is_instance and inst.parent is not None else ob).original
        if not ob.visible_camera or owner.indirect_only_get(view_layer=layer):
            invisible.add(ob.original.name)
            continue
        if ob.is_holdout or owner.holdout_get(view_layer=layer):
            holdout.add(ob.original.name)
        me = ob.to_mesh()
        try:
            if not len(me.loop_triangles):
                continue
            v, nrm, uv, mats = _mesh_triangles(ob, me)
        finally:
            ob.to_mesh_clear()
        m = np.asarray(inst.matrix_world, dtype=np.float64)
        m = np.diag([scale, scale, scale, 1.0]) @ m
        faces = np.arange(len(v)).reshape(-1, 3)
        for name in np.unique(mats):
            sel = np.nonzero(mats == name)[0]
            idx = faces[sel].ravel()
            mesh = TriangleMesh(v[idx], np.arange(len(idx)).reshape(-1, 3), None if uv is None else uv[idx], nrm[idx])
            parts.setdefault(str(name), []).append(mesh.transformed(m))
    out["groups"] = {k: concat_meshes(parts[k]) for k in sorted(parts)}
    out["lights"], out["camera_invisible"], out["holdout"] = lights, sorted(invisible), sorted(holdout)
    out["unit_scale"] = scale


_GRABBED: dict = {}  # what the engine's render() collected
_ENGINE_REGISTERED: list = []


def _engine(bpy):
    if _ENGINE_REGISTERED:  # registered once per process (it outlives opened files)
        return

    class DepsgraphGrab(bpy.types.RenderEngine):  # noqa: E306 - defined where bpy is at hand
        bl_idname = ENGINE
        bl_label = "clearstereo depsgraph"

        def render(self, depsgraph):
            _collect(bpy, depsgraph, _GRABBED)

    DepsgraphGrab.__name__ = ENGINE
    bpy.utils.register_class(DepsgraphGrab)
    _ENGINE_REGISTERED.append(DepsgraphGrab)


def open_blend(bpy, path: Path) -> None:
    try:
        with quiet_stdout(stderr=True):  # errors come back as the RuntimeError
            bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    except RuntimeError as e:
        raise BlendError(f"{path}: Blender cannot open it ({str(e).strip().splitlines()[-1]})") from None


@functools.lru_cache(maxsize=2)
def _read(resolved: str, mtime_ns: int) -> BlendWorld:
    bpy = bpy_module()
    path = Path(resolved)
    data = path.read_bytes()
    if not (data[:7] == b"BLENDER" or data[:2] == b"\x1f\x8b" or data[:4] == b"\x28\xb5\x2f\xfd"):
        raise BlendError(f"{path}: not a .blend file (it does not start with Blender's header)")
    open_blend(bpy, path)
    bs = bpy.context.scene
    materials = {m.name: node_tree(m.node_tree, bpy, "ShaderNodeOutputMaterial") for m in bpy.data.materials}
    world = node_tree(bs.world.node_tree, bpy, "ShaderNodeOutputWorld") if bs.world is not None else None
    cameras = {ob.name: camera_record(ob, bs.unit_settings.scale_length) for ob in bs.objects if ob.type == "CAMERA"}
    if bs.camera is None:  # a render needs a camera; a temporary one, unsaved
        cam = bpy.data.objects.new("clearstereo_probe", bpy.data.cameras.new("clearstereo_probe"))
        bs.collection.objects.link(cam)
        bs.camera = cam
    _engine(bpy)
    bs.render.engine = ENGINE
    bs.render.resolution_x = bs.render.resolution_y = 4
    bs.render.use_compositing = bs.render.use_sequencer = False
    _GRABBED.clear()
    with quiet_stdout():
        bpy.ops.render.render(layer=bpy.context.view_layer.name)
    if not _GRABBED.get("groups"):
        raise BlendError(f"{path}: holds no triangles that render (every mesh hidden, or none)")
    g = dict(_GRABBED)
    _GRABBED.clear()
    for mesh in g["groups"].values():  # what every renderer receives: float32 vertices
        mesh.vertices = mesh.vertices.astype(np.float32).astype(np.float64)
    return BlendWorld(
        path=path,
        sha256=hashlib.sha256(data).hexdigest()[:16],
        unit_scale=g["unit_scale"],
        groups=g["groups"],
        materials={k: v for k, v in materials.items() if k in g["groups"]},
        world=world,
        lights=g["lights"],
        cameras=cameras,
        camera_invisible=g["camera_invisible"],
        holdout=g["holdout"],
    )


def world_file(scene) -> str | None:
    """The .blend a scene's world comes from (its `blend` shapes'), or None."""
    return next((o.shape.params["path"] for o in scene.objects if o.shape.kind == "blend"), None)


def read_blend(path: str | Path) -> BlendWorld:
    """The world of a .blend (read once per process and file version; callers must not modify it)."""
    p = Path(path)
    if p.suffix.lower() != BLEND_SUFFIX:
        raise BlendError(f"{path}: expected a .blend file")
    try:
        return _read(str(p.resolve()), p.stat().st_mtime_ns)
    except FileNotFoundError:
        raise BlendError(f"{path}: no such .blend file") from None
    except OSError as e:
        raise BlendError(f"{path}: cannot read it ({e.strerror})") from None


@shape_builder("blend")  # one material's triangles of a .blend world
def load_blend_part(path: str, material: str, uv_transform: list | None = None) -> TriangleMesh:
    """The shape builder of a world part: the file's triangles of one material, in world space (metres), with
    its UVs moved by `uv_transform` (2x3 affine: the Mapping node its images are read through)."""
    w = read_blend(path)
    if material not in w.groups:
        raise ValueError(f"material: {path} has no rendered triangles with material {material!r}")
    m = w.groups[material]
    uvs = m.uvs
    if uv_transform is not None and uvs is not None:
        a = np.asarray(uv_transform, dtype=np.float64)
        if a.shape != (2, 3):
            raise ValueError(f"uv_transform: expected a 2x3 affine matrix, got shape {a.shape}")
        uvs = uvs @ a[:, :2].T + a[:, 2]
    return TriangleMesh(m.vertices, m.faces, uvs, m.normals)


def packed_copy(src: str | Path, dst: str | Path) -> Path:
    """Write a self-contained copy of the .blend `src` to `dst`: everything it links from other .blend files
    (libraries) made local, image sequences replaced by the frame they show, and every image it reads from a
    file packed into it (the bytes of the image file, so the images it yields hash as before). A moved dataset then renders in both backends without the user's
    folders or libraries."""
    bpy = bpy_module()
    open_blend(bpy, Path(src))
    with quiet_stdout(stderr=True):
        for block in [i for i in bpy.data.user_map() if getattr(i, "library", None) is not None]:
            block.make_local()
        for lib in list(bpy.data.libraries):
            bpy.data.libraries.remove(lib)
        for tree in [m.node_tree for m in bpy.data.materials if m.node_tree] + [w.node_tree for w in bpy.data.worlds if w.node_tree]:
            for node in tree.nodes:  # a sequence cannot be packed: the frame it shows (Cycles' at this frame) instead
                if node.bl_idname in ("ShaderNodeTexImage", "ShaderNodeTexEnvironment") and node.image and node.image.source == "SEQUENCE":
                    try:
                        node.image = sequence_image(node.image, node.image_user, bpy)
                    except RuntimeError:
                        pass  # its frame's file is missing: the copy keeps the sequence as the file has it
        for img in bpy.data.images:
            if img.source == "FILE" and img.packed_file is None and img.filepath and Path(bpy.path.abspath(img.filepath)).is_file():
                img.pack()

    def save(tmp: Path) -> None:
        with quiet_stdout(stderr=True):
            bpy.ops.wm.save_as_mainfile(filepath=str(tmp), copy=True, compress=True, relative_remap=False)

    Path(dst).parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(Path(dst), save)
