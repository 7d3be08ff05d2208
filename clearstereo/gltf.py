"""glTF 2.0 files (.gltf with its buffers and images, or .glb): the document, its accessors, images and the
mesh instances of its default scene.

Read here without a third-party loader, so that what the ground truth casts against is exactly the file's
triangles. Files that need what is not read here (Draco or meshopt compression, sparse accessors, KTX2 or
WebP-only images) are refused with one line naming the file and the feature.
"""

from __future__ import annotations

import base64
import functools
import json
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

GLTF_SUFFIXES = (".gltf", ".glb")
_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
# extensions whose data this reader cannot decode: a file that requires one is refused
_UNREADABLE = {
    "KHR_draco_mesh_compression": "Draco-compressed meshes (decompress it, e.g. `gltf-transform copy IN OUT`)",
    "EXT_meshopt_compression": "meshopt-compressed buffers (decompress it, e.g. `gltf-transform copy IN OUT`)",
    "KHR_texture_basisu": "KTX2/Basis textures (convert them to PNG or JPEG)",
    "EXT_texture_webp": "WebP-only textures (convert them to PNG or JPEG)",
}
NO_MATERIAL = -1  # primitives without a material (glTF's default material: white, metallic 1, roughness 1)


class GltfError(ValueError):
    """A glTF file this reader cannot use; the message names the file and what is wrong."""


@dataclass
class Gltf:
    path: Path
    doc: dict
    buffers: list[bytes]

    def image_bytes(self, index: int) -> tuple[bytes, str]:
        """(the encoded bytes, a file suffix) of image `index`, from a bufferView, a data URI or a file."""
        img = self.doc["images"][index]
        mime = img.get("mimeType", "")
        if "bufferView" in img:
            data = self._view(img["bufferView"])
        else:
            data = self._uri(img.get("uri", ""), f"images[{index}]")
            mime = mime or ("image/png" if img.get("uri", "").lower().endswith(".png") else "image/jpeg")
        if data[:8] == b"\x89PNG\r\n\x1a\n" or mime == "image/png":
            return data, ".png"
        if data[:3] == b"\xff\xd8\xff" or mime == "image/jpeg":
            return data, ".jpg"
        raise GltfError(f"{self.path}: images[{index}] is {mime or 'of an unknown type'}; PNG or JPEG expected")

    def _uri(self, uri: str, where: str) -> bytes:
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            return base64.b64decode(payload) if head.endswith(";base64") else payload.encode()
        from urllib.parse import unquote

        p = self.path.parent / unquote(uri)
        try:
            return p.read_bytes()
        except OSError as e:
            raise GltfError(f"{self.path}: {where}: cannot read {str(p)!r} ({e.strerror or e})") from None

    def _view(self, index: int) -> bytes:
        v = self.doc["bufferViews"][index]
        buf = self.buffers[v["buffer"]]
        start = v.get("byteOffset", 0)
        return buf[start : start + v["byteLength"]]

    def accessor(self, index: int) -> np.ndarray:
        """(count, width) array of accessor `index`; normalised integers are mapped to [0, 1] / [-1, 1]."""
        a = self.doc["accessors"][index]
        where = f"{self.path}: accessors[{index}]"
        if "sparse" in a:
            raise GltfError(f"{where}: sparse accessors are not read here")
        dtype, width = np.dtype(_COMPONENTS[a["componentType"]]).newbyteorder("<"), _WIDTHS[a["type"]]
        count = a["count"]
        if "bufferView" not in a:  # all zeros by the spec
            return np.zeros((count, width), dtype=np.float64 if a.get("normalized") or dtype.kind == "f" else np.int64)
        view = self.doc["bufferViews"][a["bufferView"]]
        data = self._view(a["bufferView"])
        offset, item = a.get("byteOffset", 0), dtype.itemsize * width
        stride = view.get("byteStride", item) or item
        if offset + stride * (count - 1) + item > len(data):
            raise GltfError(f"{where}: runs past the end of its buffer view")
        out = np.ndarray((count, width), dtype=dtype, buffer=data, offset=offset, strides=(stride, dtype.itemsize))
        if a.get("normalized"):
            return np.maximum(out.astype(np.float64) / np.iinfo(dtype).max, -1.0)
        return out.astype(np.float64 if dtype.kind == "f" else np.int64)


def _read(path: Path) -> Gltf:
    raw = path.read_bytes()
    bin_chunk = None
    if raw[:4] == b"glTF":
        if len(raw) < 20:
            raise GltfError(f"{path}: a truncated GLB file")
        (length,) = struct.unpack_from("<I", raw, 8)
        pos, doc = 12, None
        while pos + 8 <= min(length, len(raw)):
            size, kind = struct.unpack_from("<II", raw, pos)
            chunk = raw[pos + 8 : pos + 8 + size]
            if kind == 0x4E4F534A:  # JSON
                doc = json.loads(chunk.decode("utf-8"))
            elif kind == 0x004E4942:  # BIN
                bin_chunk = chunk
            pos += 8 + size
        if doc is None:
            raise GltfError(f"{path}: a GLB file without its JSON chunk")
    else:
        try:
            doc = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise GltfError(f"{path}: not a glTF file (neither GLB nor JSON: {e})") from None
    version = str(doc.get("asset", {}).get("version", ""))
    if not version.startswith("2."):
        raise GltfError(f"{path}: glTF {version or 'of no version'}; version 2.0 expected")
    for ext in doc.get("extensionsRequired", []):
        if ext in _UNREADABLE:
            raise GltfError(f"{path}: needs {ext}: {_UNREADABLE[ext]}")
    g = Gltf(path, doc, [])
    for k, b in enumerate(doc.get("buffers", [])):
        if "uri" not in b:
            if bin_chunk is None:
                raise GltfError(f"{path}: buffers[{k}] has no data (no uri, no GLB binary chunk)")
            g.buffers.append(bin_chunk)
        else:
            g.buffers.append(g._uri(b["uri"], f"buffers[{k}]"))
    return g


@functools.lru_cache(maxsize=8)
def _load(resolved: str, mtime_ns: int, size: int) -> Gltf:
    return _read(Path(resolved))


def read_gltf(path: str | Path) -> Gltf:
    """The parsed file (kept for the process: every part of an asset reads one file)."""
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        raise GltfError(f"{path}: no such glTF file") from None
    try:
        return _load(str(p.resolve()), st.st_mtime_ns, st.st_size)
    except (KeyError, IndexError, TypeError, struct.error) as e:
        raise GltfError(f"{path}: malformed glTF ({type(e).__name__}: {e})") from None


def _node_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major in the file
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r * np.asarray(node.get("scale", (1.0, 1.0, 1.0)), dtype=np.float64)
    m[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return m


def mesh_instances(g: Gltf) -> list[tuple[int, np.ndarray]]:
    """(mesh index, node-to-file matrix) of every mesh instance in the default scene (or all root nodes)."""
    nodes = g.doc.get("nodes", [])
    scenes = g.doc.get("scenes", [])
    if scenes:
        roots = scenes[g.doc.get("scene", 0)].get("nodes", [])
    else:
        children = {c for n in nodes for c in n.get("children", [])}
        roots = [k for k in range(len(nodes)) if k not in children]
    out, stack = [], [(k, np.eye(4), 0) for k in roots]
    while stack:
        k, parent, depth = stack.pop()
        if depth > 64:
            raise GltfError(f"{g.path}: the node tree is deeper than 64 (a cycle?)")
        m = parent @ _node_matrix(nodes[k])
        if "mesh" in nodes[k]:
            out.append((nodes[k]["mesh"], m))
        stack.extend((c, m, depth + 1) for c in nodes[k].get("children", []))
    return sorted(out, key=lambda x: (x[0], x[1].tobytes()))  # an order that does not depend on the stack


def external_files(g: Gltf) -> list[str]:
    """The relative URIs of the buffers and images a .gltf reads beside itself (none for a GLB or data URIs)."""
    from urllib.parse import unquote

    uris = [b.get("uri") for b in g.doc.get("buffers", [])] + [i.get("uri") for i in g.doc.get("images", [])]
    return sorted({unquote(u) for u in uris if u and not u.startswith("data:")})


def triangle_primitives(g: Gltf):
    """(material index, vertices (N, 3), faces (M, 3), normals or None, uvs or None, node-to-file matrix) of
    every TRIANGLES primitive of every mesh instance, in the file's own frame and UV convention."""
    for mesh_index, m in mesh_instances(g):
        for p, prim in enumerate(g.doc["meshes"][mesh_index]["primitives"]):
            where = f"{g.path}: meshes[{mesh_index}].primitives[{p}]"
            mode = prim.get("mode", 4)
            if mode != 4:
                kind = {0: "points", 1: "lines", 2: "a line loop", 3: "a line strip", 5: "a triangle strip", 6: "a triangle fan"}
                raise GltfError(f"{where}: {kind.get(mode, f'mode {mode}')}; only TRIANGLES (mode 4) is read")
            attrs = prim.get("attributes", {})
            if "POSITION" not in attrs:
                raise GltfError(f"{where}: no POSITION attribute")
            v = g.accessor(attrs["POSITION"])
            f = g.accessor(prim["indices"]).reshape(-1) if "indices" in prim else np.arange(len(v))
            if len(f) % 3 or (len(f) and (f.min() < 0 or f.max() >= len(v))):
                raise GltfError(f"{where}: indices are not whole triangles of its vertices")
            n = g.accessor(attrs["NORMAL"]) if "NORMAL" in attrs else None
            uv = g.accessor(attrs["TEXCOORD_0"]) if "TEXCOORD_0" in attrs else None
            yield prim.get("material", NO_MATERIAL), v, f.reshape(-1, 3).astype(np.int64), n, uv, m
