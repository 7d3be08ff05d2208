"""Blender datablocks as plain data, read inside the loader's render engine (`scenes.worlds.blendfile`): a material's or
the world's node tree as a dict (`materials.blendmat` classifies it), images (packed ones written out under
their content hash, so other renderers read them), lights and cameras in metres."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

from clearstereo.fileio import atomic_write


def _value(v):
    if isinstance(v, (int, float, bool, str)) or v is None:
        return v
    try:
        return [float(x) for x in v]
    except TypeError:
        return str(v)


PACKED_SUFFIX = {"PNG": ".png", "JPEG": ".jpg", "OPEN_EXR": ".exr", "HDR": ".hdr", "TIFF": ".tif"}


@functools.lru_cache(maxsize=1)
def _packed_dir() -> Path:
    """Where this process puts the images packed in .blend files (datasets copy them into DIR/assets/)."""
    import atexit
    import shutil
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="clearstereo-packed-"))
    atexit.register(shutil.rmtree, d, True)
    return d


def sequence_frame(user, scene_frame: int) -> int:
    """The frame of an image sequence an image user shows at `scene_frame`, as Blender computes it for a render
    (start, duration, offset, cyclic)."""
    n = int(user.frame_duration)
    if n == 0:
        return 0
    f = scene_frame - int(user.frame_start) + 1
    if user.use_cyclic:
        f %= n
        f = n if f == 0 else f
    f = min(max(f, 0), n)
    return f + int(user.frame_offset)


def sequence_image(img, user, bpy):
    """The single image file of the frame a sequence shows at the scene's frame, loaded as an image of its own
    (what Cycles renders, and what other renderers can read), in the sequence's colour space."""
    user.frame_current = sequence_frame(user, bpy.context.scene.frame_current)
    path = img.filepath_from_user(image_user=user)
    frame = bpy.data.images.load(path, check_existing=True)
    frame.colorspace_settings.name = img.colorspace_settings.name
    frame.alpha_mode = img.alpha_mode
    return frame


def image_record(img, bpy, user=None) -> dict:
    """What a material needs of an image: its file, whether it is packed, colour space, and its mean. An image
    sequence is the file of the frame it shows (`user`: the node's image user)."""
    if img is None:
        return {"path": None}
    if img.source == "SEQUENCE" and user is not None:
        try:
            return {**image_record(sequence_image(img, user, bpy), bpy), "sequence": img.name}
        except RuntimeError:  # the frame's file is missing: recorded as unreadable below
            pass
    out = {
        "name": img.name,
        "path": str(Path(bpy.path.abspath(img.filepath, library=img.library)).resolve()) if img.filepath else None,
        "packed": img.packed_file is not None,
        "colorspace": img.colorspace_settings.name,
        "source": img.source,
    }
    if img.packed_file is not None:  # a file of its own, named by its content, so other renderers can read it
        data = bytes(img.packed_file.data)
        suffix = PACKED_SUFFIX.get(img.file_format, Path(img.filepath).suffix or ".img")
        path = _packed_dir() / f"{hashlib.sha256(data).hexdigest()[:16]}{suffix}"
        if not path.exists():
            atomic_write(path, lambda tmp: tmp.write_bytes(data))
        out["path"] = str(path)
    w, h = img.size[:]
    out["size"] = [int(w), int(h)]
    if w * h > 0:  # reading the size loads the pixels; the mean decides classes of image-driven inputs
        px = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(px)
        out["mean"] = [float(c) for c in px.reshape(-1, 4).mean(0)]
    return out


def node_tree(tree, bpy, output_type: str) -> dict | None:
    """A node tree as a plain dict: {"output": the active output's name, "nodes": {name: {type, inputs, ...}}},
    each input {"name", "value"} or {"name", "link": [node, output socket identifier]}; reroutes followed."""
    if tree is None:
        return None
    nodes = {}
    active = None
    for n in tree.nodes:
        rec = {"type": n.bl_idname, "mute": bool(n.mute), "inputs": {}}
        for s in n.inputs:
            if not s.enabled:
                continue
            links = [lk for lk in s.links if not lk.is_muted] if s.is_linked else []
            if links:
                src, out = links[0].from_node, links[0].from_socket
                while src.bl_idname == "NodeReroute" and src.inputs[0].is_linked:
                    lk = src.inputs[0].links[0]
                    src, out = lk.from_node, lk.from_socket
                rec["inputs"][s.identifier] = {"name": s.name, "link": [src.name, out.identifier]}
            else:
                rec["inputs"][s.identifier] = {"name": s.name, "value": _value(getattr(s, "default_value", None))}
        for prop in ("distribution", "blend_type", "operation", "data_type", "space", "falloff", "vector_type", "uv_map"):
            if hasattr(n, prop):
                rec[prop] = str(getattr(n, prop))
        if n.bl_idname in ("ShaderNodeTexImage", "ShaderNodeTexEnvironment"):
            rec["image"] = image_record(n.image, bpy, n.image_user)
            rec["projection"] = str(getattr(n, "projection", ""))
            rec["interpolation"], rec["extension"] = str(getattr(n, "interpolation", "")), str(getattr(n, "extension", ""))
        if n.bl_idname == output_type and getattr(n, "target", "ALL") in ("ALL", "CYCLES"):
            if active is None or n.is_active_output:
                active = n.name
        nodes[n.name] = rec
    return {"output": active, "nodes": nodes}


def light_record(ob, matrix, scale: float) -> dict:
    d = ob.data
    m = np.asarray(matrix, dtype=np.float64)
    rec = {
        "name": ob.name,
        "type": d.type,
        "energy": float(d.energy),
        "color": [float(c) for c in d.color],
        "position": [float(c) for c in m[:3, 3] * scale],
        "direction": [float(c) for c in -m[:3, 2] / np.linalg.norm(m[:3, 2])],  # lamps shine along their -z
        "radius": float(getattr(d, "shadow_soft_size", 0.0)) * scale,
        "visible_camera": bool(ob.visible_camera),
    }
    if d.type == "SPOT":
        rec["spot_size"], rec["spot_blend"] = float(d.spot_size), float(d.spot_blend)
    if d.type == "SUN":
        rec["angle"] = float(d.angle)
    if d.type == "AREA":
        sx = float(np.linalg.norm(m[:3, 0])) * scale
        sy = float(np.linalg.norm(m[:3, 1])) * scale
        rec["shape"] = str(d.shape)
        rec["size"] = [float(d.size) * sx, float(d.size_y if d.shape in ("RECTANGLE", "ELLIPSE") else d.size) * sy]
        rec["axes"] = [[float(c) for c in m[:3, 0] / np.linalg.norm(m[:3, 0])], [float(c) for c in m[:3, 1] / np.linalg.norm(m[:3, 1])]]
    return rec


def camera_record(ob, scale: float) -> dict:
    c = ob.data
    m = np.asarray(ob.matrix_world, dtype=np.float64)
    m[:3, 3] *= scale
    return {
        "type": str(c.type),
        "matrix": m.tolist(),  # camera-to-world in Blender's camera axes (looks along -z, +y up)
        "lens": float(c.lens),
        "sensor_width": float(c.sensor_width),
        "sensor_height": float(c.sensor_height),
        "sensor_fit": str(c.sensor_fit),
        "shift_x": float(c.shift_x),
        "shift_y": float(c.shift_y),
    }
