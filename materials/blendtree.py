"""Reading a Blender material's node tree (as `scenes.worlds.blenddata` records it): its nodes' inputs as constants or
the images that drive them, the image files other renderers can read, and the UV mapping they are read
through. `materials.blendmat` classifies the tree with these."""

from __future__ import annotations

import numpy as np

EXACT = 0.02  # a weight this close to 0 or 1 is taken as exactly that for Mitsuba
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


class Unclassified(ValueError):
    pass


class Tree:
    def __init__(self, name: str, tree: dict):
        self.name, self.nodes = name, tree["nodes"]
        self.refusals: list[str] = []  # why our material would not be what Cycles renders
        self.mappings: list[np.ndarray] = []  # the UV transform of each image read for Mitsuba (3x3)

    def refuse(self, why: str) -> None:
        if why not in self.refusals:
            self.refusals.append(why)

    def unclassified(self, node: str, why: str) -> Unclassified:
        t = self.nodes[node]["type"] if node in self.nodes else "?"
        return Unclassified(f"material {self.name!r}: node {node!r} ({t}): {why}")

    def input(self, node: str, ident: str) -> dict:
        return self.nodes[node]["inputs"].get(ident, {"name": ident, "value": None})

    def image_node(self, name: str) -> dict | None:
        """The image texture node `name`, or None if it is another node; an image without pixels is an error."""
        n = self.nodes[name]
        if n["type"] != "ShaderNodeTexImage":
            return None
        if not n["image"].get("mean"):
            raise self.unclassified(name, f"its image {n['image'].get('name')!r} cannot be read ({n['image'].get('path')})")
        return n

    def scalar(self, node: str, ident: str, default: float) -> float:
        """The input's value: its own, or the mean of an image texture's (Mitsuba then refused)."""
        s = self.input(node, ident)
        if "link" not in s:
            v = s["value"]
            return default if v is None else float(v if not isinstance(v, list) else v[0])
        src, _out = s["link"]
        n = self.image_node(src)
        if n is not None:
            self.refuse(f"{s['name']} from image {n['image'].get('name')!r} (taken at its mean)")
            return float(sum(n["image"]["mean"][:3]) / 3)
        raise self.unclassified(src, f"drives {s['name']!r} of {node!r}; only constants and image textures are read")

    def colour(self, node: str, ident: str) -> tuple[tuple[float, float, float], dict | None]:
        """(constant or mean colour, the image texture node it comes from or None)."""
        s = self.input(node, ident)
        if "link" not in s:
            v = s["value"] or [0.8, 0.8, 0.8]
            return (float(v[0]), float(v[1]), float(v[2])), None
        src, _out = s["link"]
        n = self.image_node(src)
        if n is not None:
            mean = n["image"]["mean"]
            return (mean[0], mean[1], mean[2]), {**n, "node": src}
        raise self.unclassified(src, f"drives {s['name']!r} of {node!r}; only constants and image textures are read")


def image_file(t: Tree, tex: dict, role: str, colorspace: tuple[str, ...] | None) -> str | None:
    """The image file Mitsuba can read for an image texture node, or None (refused, with the reason)."""
    img = tex["image"]
    mapping, why = _mapping(t, tex)
    if why is not None:
        t.refuse(f"{role} image {img.get('name')!r} read through {why}; the UV map or a Mapping of it turned about Z is drawn")
    elif not img.get("path"):
        t.refuse(f"{role} image {img.get('name')!r} has no file")
    elif img.get("source") != "FILE":
        t.refuse(f"{role} image {img.get('name')!r} is not a single image file ({img.get('source')})")
    elif not img["path"].lower().endswith(IMAGE_SUFFIXES):
        t.refuse(f"{role} image {img.get('name')!r} is not a PNG or JPEG file")
    elif colorspace is not None and img.get("colorspace") not in colorspace:
        t.refuse(f"{role} image {img.get('name')!r} in colour space {img.get('colorspace')!r} (expected {' or '.join(colorspace)})")
    else:
        t.mappings.append(mapping)
        return img["path"]
    return None


def _is_uv(t: Tree, link) -> bool:
    """Is this link the mesh's UV map (a Texture Coordinate node's UV, or a UV Map node naming no other map)?"""
    n = t.nodes[link[0]]
    return (n["type"] == "ShaderNodeTexCoord" and link[1] == "UV") or (n["type"] == "ShaderNodeUVMap" and not n.get("uv_map"))


def _mapping(t: Tree, tex: dict) -> tuple[np.ndarray, str | None]:
    """(3x3 affine UV transform, None) an image texture node reads the UV map through: identity, or a Mapping
    node of the UV map (Point, Texture or Vector type; rotation about Z only, as a UV transform must be); or
    (identity, why not)."""
    link = tex["inputs"].get("Vector", {}).get("link")
    if link is None or _is_uv(t, link):
        return np.eye(3), None
    n = t.nodes[link[0]]
    if n["type"] != "ShaderNodeMapping":
        return np.eye(3), f"node {link[0]!r} ({n['type']})"
    src = n["inputs"].get("Vector", {}).get("link")
    if src is None or not _is_uv(t, src):
        return np.eye(3), f"Mapping {link[0]!r} of something other than the UV map"
    if any("link" in n["inputs"].get(k, {}) for k in ("Location", "Rotation", "Scale")):
        return np.eye(3), f"Mapping {link[0]!r} with linked inputs"
    value = lambda k, d: [float(c) for c in (n["inputs"].get(k, {}).get("value") or d)]  # noqa: E731
    (lx, ly, _), (rx, ry, rz), (sx, sy, _) = value("Location", (0, 0, 0)), value("Rotation", (0, 0, 0)), value("Scale", (1, 1, 1))
    kind = n.get("vector_type", "POINT")
    if abs(rx) > 1e-9 or abs(ry) > 1e-9:
        return np.eye(3), f"Mapping {link[0]!r} turned about X or Y ({rx:.3g}, {ry:.3g} rad)"
    if kind not in ("POINT", "TEXTURE", "VECTOR") or min(abs(sx), abs(sy)) < 1e-12:
        return np.eye(3), f"Mapping {link[0]!r} of type {kind} and scale {sx:.3g}, {sy:.3g}"
    c, s = np.cos(rz), np.sin(rz)
    move, turn, scale = (
        np.array([[1, 0, lx], [0, 1, ly], [0, 0, 1.0]]),
        np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]),
        np.diag([sx, sy, 1.0]),
    )
    if kind == "POINT":  # Blender: location + rotation (scale x vector)
        return move @ turn @ scale, None
    if kind == "VECTOR":  # no location
        return turn @ scale, None
    return np.linalg.inv(move @ turn @ scale), None  # TEXTURE: the inverse of Point


def uv_transform(t: Tree) -> list[list[float]] | None:
    """The one UV transform every image Mitsuba reads of this material goes through (None: the UV map as it is);
    images through different ones are refused."""
    if not t.mappings or all(np.allclose(m, np.eye(3)) for m in t.mappings):
        return None
    if any(not np.allclose(m, t.mappings[0]) for m in t.mappings):
        t.refuse("images read through different Mappings (one UV transform per material is drawn)")
        return None
    return [[round(float(v), 12) for v in row] for row in t.mappings[0][:2]]
