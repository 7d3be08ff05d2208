"""Our materials as Cycles node trees: one surface shader per material kind (`SHADERS`), and the volume of a
medium. The Blender backend builds each material's tree through `Tree`."""

from __future__ import annotations

import math

import numpy as np

from clearstereo.materials.spec import Material, coat_ior
from clearstereo.materials.surface_maps import alpha_image, roughness_image
from clearstereo.materials.textures import texture_image


class Tree:
    """One material's node tree while it is built: new nodes, links, and the sockets our inputs feed."""

    def __init__(self, backend, key: str, node_tree):
        self.backend, self.key = backend, key
        self.nodes, self.links = node_tree.nodes, node_tree.links

    def new(self, kind: str):
        return self.nodes.new(kind)

    def link(self, src, dst) -> None:
        self.links.new(src, dst)

    def image_into(self, socket, name: str, pixels: np.ndarray, colorspace: str = "Linear Rec.709", interpolation: str = "Linear") -> None:
        """A repeating image texture on the mesh's UVs, linked into `socket`."""
        tex = self.new("ShaderNodeTexImage")
        tex.image = self.backend.image(f"{self.key}_{name}", pixels, colorspace)
        tex.interpolation, tex.extension = interpolation, "REPEAT"
        self.link(self.new("ShaderNodeTexCoord").outputs["UV"], tex.inputs["Vector"])
        self.link(tex.outputs["Color"], socket)

    def colour(self, socket, m: Material) -> None:
        if m.texture is None:
            socket.default_value = (*m.color, 1.0)
        else:
            self.image_into(socket, "texture", texture_image(m.texture))

    def roughness(self, socket, m: Material) -> None:
        if m.roughness_map is None:
            socket.default_value = math.sqrt(m.roughness)  # our roughness is the GGX alpha; Blender's slider is sqrt(alpha)
        else:  # per texel
            alpha = roughness_image(m.roughness, m.roughness_map)
            self.image_into(socket, "roughness", np.repeat(np.sqrt(alpha)[..., None], 3, axis=2))

    def covered(self, surface, m: Material):
        """The surface output where the material is there (alpha, or its cut-out image), else a Transparent BSDF:
        Cycles' Principled alpha, and what Mitsuba's mask draws."""
        if m.alpha_map is None and m.alpha == 1.0:
            return surface
        mix = self.new("ShaderNodeMixShader")
        self.link(self.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[1])
        self.link(surface, mix.inputs[2])
        if m.alpha_map is None:
            mix.inputs["Fac"].default_value = m.alpha
        else:
            a = alpha_image(m.alpha_map)
            closest = m.alpha_map.filter == "nearest"
            self.image_into(mix.inputs["Fac"], "alpha", np.repeat(a[..., None], 3, axis=2), "Non-Color", "Closest" if closest else "Linear")
        return mix.outputs[0]


# One surface shader per material kind (materials.spec.MATERIAL_KINDS): (tree, material, per-face IOR attribute
# or None) -> the BSDF node whose first output is the surface.
SHADERS: dict = {}


def _shader(kind: str):
    def register(fn):
        SHADERS[kind] = fn
        return fn

    return register


@_shader("diffuse")
def _diffuse(tree: Tree, m: Material, ior_attribute):
    bsdf = tree.new("ShaderNodeBsdfDiffuse")
    tree.colour(bsdf.inputs["Color"], m)
    return bsdf


@_shader("plastic")
def _plastic(tree: Tree, m: Material, ior_attribute):
    bsdf = tree.new("ShaderNodeBsdfPrincipled")
    tree.colour(bsdf.inputs["Base Color"], m)
    bsdf.inputs["Roughness"].default_value = math.sqrt(m.roughness)
    bsdf.inputs["IOR"].default_value = coat_ior(m.specular)
    bsdf.inputs["Metallic"].default_value = 0.0
    return bsdf


@_shader("conductor")
def _conductor(tree: Tree, m: Material, ior_attribute):
    bsdf = tree.new("ShaderNodeBsdfGlossy")  # a tinted perfect reflector, as Mitsuba's conductor 'none'
    bsdf.distribution = "GGX"
    bsdf.inputs["Color"].default_value = (*m.color, 1.0)
    tree.roughness(bsdf.inputs["Roughness"], m)
    return bsdf


@_shader("dielectric")
def _dielectric(tree: Tree, m: Material, ior_attribute):
    bsdf = tree.new("ShaderNodeBsdfGlass")
    bsdf.distribution = "GGX"
    bsdf.inputs["Color"].default_value = (*m.tint, 1.0)
    tree.roughness(bsdf.inputs["Roughness"], m)
    bsdf.inputs["IOR"].default_value = m.ior / m.ext_ior  # Cycles takes the relative index (normal side = outside)
    if ior_attribute:  # per face (a medium's surfaces in one object, see _volume_object)
        attr = tree.new("ShaderNodeAttribute")
        attr.attribute_type, attr.attribute_name = "GEOMETRY", ior_attribute
        tree.link(attr.outputs["Fac"], bsdf.inputs["IOR"])
    return bsdf


@_shader("emitter")
def _emitter(tree: Tree, m: Material, ior_attribute):
    """Radiance from its front face only, as Mitsuba's area emitter (strength 1 = radiance)."""
    bsdf = tree.new("ShaderNodeEmission")
    bsdf.inputs["Color"].default_value = (*m.color, 1.0)
    front = tree.new("ShaderNodeMath")
    front.operation = "SUBTRACT"
    front.inputs[0].default_value = 1.0
    tree.link(tree.new("ShaderNodeNewGeometry").outputs["Backfacing"], front.inputs[1])
    tree.link(front.outputs[0], bsdf.inputs["Strength"])
    return bsdf


def volume_shader(tree: Tree, md):
    """sigma_s = density * albedo, sigma_a = density * (1 - albedo), as Mitsuba's homogeneous medium; a density
    per channel (coloured glass) absorbs only: Cycles absorbs Density * (1 - Color), so Density is the largest
    channel's and Color takes the rest."""
    if md.coloured:
        absorb = tree.new("ShaderNodeVolumeAbsorption")
        top = max(md.density)
        absorb.inputs["Color"].default_value = (*(1.0 - d / top for d in md.density), 1.0)
        absorb.inputs["Density"].default_value = top
        return absorb.outputs[0]
    scatter, absorb, add = (tree.new("ShaderNodeVolumeScatter"), tree.new("ShaderNodeVolumeAbsorption"), tree.new("ShaderNodeAddShader"))
    scatter.inputs["Color"].default_value = (*md.albedo, 1.0)
    absorb.inputs["Color"].default_value = (*md.albedo, 1.0)  # absorbs density * (1 - colour)
    scatter.inputs["Density"].default_value = absorb.inputs["Density"].default_value = md.density
    scatter.inputs["Anisotropy"].default_value = md.anisotropy
    tree.link(scatter.outputs[0], add.inputs[0])
    tree.link(absorb.outputs[0], add.inputs[1])
    return add.outputs[0]
