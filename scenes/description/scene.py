"""The renderer-independent scene description and its JSON form (`scene.json`).

Conventions: world z is up; cameras use OpenCV axes (x right, y down, z forward) and `pose` is the left
camera's camera-to-world matrix. The right camera is the left one moved by +baseline along its own x axis,
with the same intrinsics (a rectified pair), so disparity = x_left - x_right = fx * baseline / Z.
Pixel (i, j) (row, column) is sampled by the ray through image point (j + 0.5, i + 0.5).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from clearstereo.materials.spec import Material
from clearstereo.scenes.geometry.mesh import TriangleMesh
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.schema import SchemaError, from_dict, to_dict

SCHEMA_VERSION = 1
RGB = tuple[float, float, float]
Matrix4 = tuple[tuple[float, float, float, float], ...]
IDENTITY: Matrix4 = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))


def _check_matrix(m: Matrix4, name: str, rigid: bool) -> None:
    a = np.asarray(m, dtype=np.float64)
    if a.shape != (4, 4) or not np.isfinite(a).all():
        raise ValueError(f"{name}: expected a finite 4x4 matrix")
    if not np.allclose(a[3], (0, 0, 0, 1)):
        raise ValueError(f"{name}: last row must be [0, 0, 0, 1]")
    r = a[:3, :3]
    if rigid and not (np.allclose(r @ r.T, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0):
        raise ValueError(f"{name}: rotation part must be orthonormal with det +1")
    if not rigid and abs(np.linalg.det(r)) < 1e-12:
        raise ValueError(f"{name}: singular transform")


def material_key(index: int, template: str) -> str:
    """A sampled material's key in scene.materials: its number and the template it came from (m<NNN>_<template>)."""
    return f"m{index:03d}_{template}"


def material_template(key: str) -> str:
    """The template a sampled material came from (the inverse of `material_key`); other keys are their own."""
    head, sep, rest = key.partition("_")
    return rest if sep and len(head) == 4 and head[0] == "m" and head[1:].isdigit() else key


@dataclass
class StereoRig:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    baseline: float
    pose: Matrix4 = IDENTITY  # left camera-to-world, OpenCV axes

    def __post_init__(self):
        if self.width < 1 or self.height < 1:
            raise ValueError("rig.width/height: expected positive integers")
        if self.fx <= 0 or self.fy <= 0 or self.baseline <= 0:
            raise ValueError("rig.fx/fy/baseline: expected positive values")
        _check_matrix(self.pose, "rig.pose", rigid=True)

    def camera_to_world(self, view: str) -> np.ndarray:
        m = np.asarray(self.pose, dtype=np.float64).copy()
        if view == "right":
            m[:3, 3] += m[:3, 0] * self.baseline
        elif view != "left":
            raise ValueError(f"view: expected 'left' or 'right', got {view!r}")
        return m

    def pixel_rays(self, view: str) -> tuple[np.ndarray, np.ndarray]:
        """Origins and directions (H*W, 3) of pixel-centre rays, row-major. Each direction has camera-z = 1,
        so the ray parameter t of a hit is its planar depth Z."""
        m = self.camera_to_world(view)
        j, i = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
        cam = np.stack([(j + 0.5 - self.cx) / self.fx, (i + 0.5 - self.cy) / self.fy, np.ones_like(j)], -1)
        dirs = cam.reshape(-1, 3) @ m[:3, :3].T
        return np.broadcast_to(m[:3, 3], dirs.shape).copy(), dirs

    def calib(self) -> dict:
        return {k: getattr(self, k) for k in ("fx", "fy", "cx", "cy", "baseline", "width", "height")}


@dataclass
class Shape:
    kind: str  # a builder in scenes.geometry.shapes.BUILDERS
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class SceneObject:
    name: str
    shape: Shape
    material: str  # key into Scene.materials
    transform: Matrix4 = IDENTITY  # object-to-world
    family: str = "custom"  # glassware, primitive, pane, mirror, mesh, background, light, ...

    def __post_init__(self):
        _check_matrix(self.transform, "transform", rigid=False)


@dataclass
class Light:
    """A light without area (both renderers sample them directly). point: at `position`; spot: at `position`
    shining along `direction` within `cone_deg` of it (hard edged); sun: parallel light travelling along
    `direction`. `color` is linear RGB radiant intensity (W/sr) for point and spot, and irradiance (W/m^2) on a
    surface facing the sun. `temperature_k` records the colour temperature `color` was made from."""

    kind: Literal["point", "spot", "sun"]
    color: RGB = (1.0, 1.0, 1.0)
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    cone_deg: float = 30.0
    temperature_k: float | None = None

    def __post_init__(self):
        if self.kind not in ("point", "spot", "sun"):
            raise ValueError(f"kind: unknown light kind {self.kind!r} (known: point, spot, sun)")
        if min(self.color) < 0 or not np.isfinite(self.color).all():
            raise ValueError("color: expected finite values >= 0")
        if not np.linalg.norm(self.direction) > 0:
            raise ValueError("direction: expected a non-zero vector")
        if not 0 < self.cone_deg < 90:
            raise ValueError(f"cone_deg: expected 0 < cone_deg < 90, got {self.cone_deg}")


@dataclass
class Environment:
    """Distant lighting: a constant colour, a sky gradient over elevation (ground, horizon, zenith), a
    procedural sky (the gradient brightened around the sun, whose direct light is a `sun` Light) or a map."""

    kind: Literal["constant", "gradient", "sky", "envmap"] = "constant"
    color: RGB = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    ground: RGB = (0.3, 0.28, 0.25)
    horizon: RGB = (1.0, 1.0, 1.0)
    zenith: RGB = (0.45, 0.6, 1.0)
    # envmap: an equirectangular HDR file (.exr/.hdr) in Blender's convention (the image centre looks along
    # world +x, z up), turned about z by rotation_deg and scaled by intensity.
    path: str | None = None
    rotation_deg: float = 0.0
    # sky: the unit direction towards the sun, and how bright the sky is around it (times the gradient)
    sun_direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    glow: float = 0.0

    def __post_init__(self):
        if self.kind == "envmap" and not self.path:
            raise ValueError("environment.path: required for an envmap")
        if self.kind == "sky" and not np.linalg.norm(self.sun_direction) > 0:
            raise ValueError("environment.sun_direction: expected a non-zero vector for a sky")


@dataclass
class Scene:
    rig: StereoRig
    objects: list[SceneObject]
    materials: dict[str, Material]
    environment: Environment = field(default_factory=Environment)
    lights: list[Light] = field(default_factory=list)
    schema_version: int = SCHEMA_VERSION
    info: dict[str, Any] = field(default_factory=dict)  # provenance: layout, seed, sampler version

    def __post_init__(self):
        if self.schema_version != SCHEMA_VERSION:
            raise ValueError(f"schema_version: expected {SCHEMA_VERSION}, got {self.schema_version}")
        for k, obj in enumerate(self.objects):
            if obj.material not in self.materials:
                raise SchemaError(f"scene.objects[{k}].material: {obj.material!r} is not in scene.materials")
        if len(self.objects) > 65535:
            raise ValueError("objects: at most 65535 (instance ids are uint16)")

    @property
    def has_media(self) -> bool:
        """Whether an object's material holds a scattering medium (renderers then trace volumes, longer)."""
        return any(self.materials[o.material].medium is not None for o in self.objects)

    def world_meshes(self, only: list[int] | None = None) -> list[TriangleMesh]:
        """Every object's mesh (or those of the objects `only` lists) in world space with vertices rounded to
        float32: the exact triangles the renderers receive, so the ground truth is computed on the same geometry
        that is drawn."""
        out = []
        for k, obj in enumerate(self.objects):
            if only is not None and k not in only:
                continue
            try:
                mesh = build_mesh(obj.shape.kind, obj.shape.params, f"objects[{k}].shape")
            except ValueError as e:
                raise SchemaError(f"scene.{e}") from None
            mesh = mesh.transformed(np.asarray(obj.transform))
            mesh.vertices = mesh.vertices.astype(np.float32).astype(np.float64)
            if mesh.normals is not None:
                mesh.normals = mesh.normals.astype(np.float32).astype(np.float64)
            out.append(mesh)
        return out

    def user_files(self) -> list[tuple[str, Any]]:
        """(path, setter) of every file the scene reads: user meshes, glTF assets, a .blend world, image textures and
        normal maps."""
        out = []
        for obj in self.objects:
            if obj.shape.kind in ("file", "gltf", "blend"):
                out.append((obj.shape.params["path"], lambda v, p=obj.shape.params: p.__setitem__("path", v)))
        for m in self.materials.values():
            if m.texture is not None and m.texture.kind == "image":
                out.append((m.texture.path, lambda v, t=m.texture: setattr(t, "path", v)))
            if m.roughness_map is not None and m.roughness_map.kind == "image":
                out.append((m.roughness_map.path, lambda v, r=m.roughness_map: setattr(r, "path", v)))
            if m.bump_map is not None and m.bump_map.kind == "image":
                out.append((m.bump_map.path, lambda v, b=m.bump_map: setattr(b, "path", v)))
            if m.alpha_map is not None:
                out.append((m.alpha_map.path, lambda v, a=m.alpha_map: setattr(a, "path", v)))
        if self.environment.kind == "envmap":
            out.append((self.environment.path, lambda v, e=self.environment: setattr(e, "path", v)))
        return out

    def to_json(self) -> str:
        return json.dumps(to_dict(self), indent=1)


def scene_from_dict(data: Any, where: str = "scene") -> Scene:
    if isinstance(data, dict) and data.get("schema_version", SCHEMA_VERSION) != SCHEMA_VERSION:
        raise SchemaError(f"{where}.schema_version: expected {SCHEMA_VERSION}, got {data.get('schema_version')!r}")
    return from_dict(Scene, data, where)


def load_scene(path: str | os.PathLike) -> Scene:
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise SchemaError(f"{path}: cannot read ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise SchemaError(f"{path}: not valid JSON: {e}") from None
    scene = scene_from_dict(data, str(path))
    for file_path, set_path in scene.user_files():
        if not Path(file_path).is_absolute():  # relative paths are relative to the scene file
            set_path(str((path.parent / file_path).resolve()))
    return scene


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> Matrix4:
    """Camera-to-world matrix (OpenCV axes) of a camera at `eye` looking at `target`."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: view direction parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, eye
    return to_matrix(m)


def to_matrix(m: np.ndarray) -> Matrix4:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(m, dtype=np.float64))


def trs(translation=(0.0, 0.0, 0.0), rotation: np.ndarray | None = None, scale=1.0) -> Matrix4:
    """Translation * rotation (3x3) * uniform or per-axis scale."""
    m = np.eye(4)
    r = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    m[:3, :3] = r @ np.diag(np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,)))
    m[:3, 3] = translation
    return to_matrix(m)
