"""A GLB file written from scratch for the asset tests (tests of several folders import it): a textured plinth,
a steel post instanced twice and a glass block in a node tree, in glTF's Y-up frame."""

import io
import json
import struct

import numpy as np

# a box in glTF's Y-up frame: 8 corners, 12 outward CCW triangles
CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (0.0, 1.0) for z in (-0.5, 0.5)], dtype=np.float32)
FACES = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]],
    dtype=np.uint16,
)
RED, BLUE = (200, 30, 30), (30, 30, 200)
MR = (0, 128, 255)  # a metallic-roughness texture: roughness 128/255 (G), metallic 1 (B)


def box(size):
    return CORNERS * np.asarray(size, np.float32)


def quat_y(deg):
    a = np.deg2rad(deg) / 2
    return [0.0, float(np.sin(a)), 0.0, float(np.cos(a))]


def png(colour=None) -> bytes:
    from PIL import Image

    img = np.zeros((4, 4, 3), np.uint8)
    img[:] = RED if colour is None else colour
    if colour is None:
        img[:2, :2] = BLUE  # top-left quarter blue
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


NODES = [
    {"children": [1, 2, 3, 4], "translation": [0.0, 0.0, 0.0]},
    {"mesh": 0},  # the plinth, textured
    {"mesh": 1, "translation": [0.05, 0.04, 0.0], "rotation": quat_y(30), "scale": [1.0, 2.0, 1.0]},  # a steel post
    {"mesh": 1, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -0.05, 0.04, 0.0, 1]},  # the same post again
    {"mesh": 2, "translation": [0.0, 0.04, 0.035]},  # a glass block
]


def write_glb(path, extensions_required=(), mode=4, post_material=1):
    """A GLB: a textured plinth, a steel post instanced twice, a glass block, in a node tree (post_material None:
    the post has no material, glTF's default)."""
    blobs, views, accessors = [], [], []

    def add(data: bytes, **accessor):
        while sum(len(b) for b in blobs) % 4:
            blobs.append(b"\0")
        views.append({"buffer": 0, "byteOffset": sum(len(b) for b in blobs), "byteLength": len(data)})
        blobs.append(data)
        if accessor:
            accessors.append({"bufferView": len(views) - 1, **accessor})
            return len(accessors) - 1
        return len(views) - 1

    meshes = []
    for size, material in (((0.2, 0.04, 0.12), 0), ((0.02, 0.05, 0.02), post_material), ((0.06, 0.05, 0.03), 2)):
        v = box(size)
        uv = np.stack([(v[:, 0] / size[0]) + 0.5, (v[:, 2] / size[2]) + 0.5], 1).astype(np.float32)
        pos = add(v.tobytes(), componentType=5126, count=len(v), type="VEC3", min=v.min(0).tolist(), max=v.max(0).tolist())
        tex = add(uv.tobytes(), componentType=5126, count=len(uv), type="VEC2")
        idx = add(FACES.tobytes(), componentType=5123, count=FACES.size, type="SCALAR")
        meshes.append(
            {
                "primitives": [
                    {
                        "attributes": {"POSITION": pos, "TEXCOORD_0": tex},
                        "indices": idx,
                        "mode": mode,
                        **({} if material is None else {"material": material}),
                    }
                ]
            }
        )
    image_view, mr_view = add(png()), add(png(MR))
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": NODES,
        "meshes": meshes,
        "materials": [
            {"name": "painted", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 0.8}},
            {
                "name": "steel",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.9, 0.9, 0.9, 1],
                    "metallicFactor": 1.0,
                    "roughnessFactor": 0.3,
                    "metallicRoughnessTexture": {"index": 1},
                },
            },
            {
                "name": "glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
                "extensions": {
                    "KHR_materials_transmission": {"transmissionFactor": 1.0},
                    "KHR_materials_ior": {"ior": 1.45},
                    "KHR_materials_volume": {"thicknessFactor": 0.01, "attenuationDistance": 0.05, "attenuationColor": [0.8, 0.9, 1.0]},
                },
                "normalTexture": {"index": 0},
            },
        ],
        "textures": [{"source": 0}, {"source": 1}],
        "images": [{"bufferView": image_view, "mimeType": "image/png"}, {"bufferView": mr_view, "mimeType": "image/png"}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": sum(len(b) for b in blobs)}],
        "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume", *extensions_required],
        "extensionsRequired": list(extensions_required),
    }
    body = json.dumps(doc).encode()
    body += b" " * (-len(body) % 4)
    binary = b"".join(blobs)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(body) + 8 + len(binary)
    path.write_bytes(
        b"glTF"
        + struct.pack("<II", 2, total)
        + struct.pack("<II", len(body), 0x4E4F534A)
        + body
        + struct.pack("<II", len(binary), 0x004E4942)
        + binary
    )
    return path
