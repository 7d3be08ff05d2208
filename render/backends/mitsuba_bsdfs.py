"""Our materials as Mitsuba BSDF plugin dicts: one per material kind (`BSDFS`), before the normal map and the
two-sided wrapper the backend adds."""

from __future__ import annotations

import math

import numpy as np

from clearstereo.materials.spec import Material, coat_ior
from clearstereo.materials.surface_maps import roughness_image
from clearstereo.materials.textures import texture_image


def rgb(c) -> dict:
    return {"type": "rgb", "value": [float(v) for v in c]}


class Inputs:
    """What a BSDF handler may ask for (as `blender_shaders.Tree` is a Cycles shader's): a material's colour and
    GGX alpha as Mitsuba values, a constant or a bitmap of our pixels."""

    def __init__(self, mi):
        self.mi = mi
        # One Mitsuba bitmap an image while a scene is translated (`forget` after it): a material shared by
        # many meshes (walls, a table's legs) is flipped and copied once. Keyed by the pixels' memory; the
        # image is kept beside its bitmap, so that memory stays its own until `forget`.
        self._bitmaps: dict[tuple, object] = {}

    def forget(self) -> None:
        self._bitmaps.clear()

    def bitmap(self, img: np.ndarray) -> dict:
        """A repeating texture of our image pixels (colour, roughness or normals, taken as they are). Our images
        store row 0 at v = 1 (OpenGL/Blender); Mitsuba looks rows up from v = 0 downward, so flip."""
        key = (img.__array_interface__["data"][0], img.shape, img.strides, img.dtype.str)
        if key not in self._bitmaps:
            self._bitmaps[key] = (img, self.mi.Bitmap(np.ascontiguousarray(img[::-1])))  # the image kept: its memory is the key
        return {
            "type": "bitmap",
            "bitmap": self._bitmaps[key][1],
            "filter_type": "bilinear",
            "wrap_mode": "repeat",
            "raw": True,
        }

    def colour(self, m: Material) -> dict:
        return rgb(m.color) if m.texture is None else self.bitmap(texture_image(m.texture))

    def alpha(self, m: Material):
        if m.roughness_map is None:
            return m.roughness
        return self.bitmap(roughness_image(m.roughness, m.roughness_map)[..., None])


# One BSDF per material kind (materials.spec.MATERIAL_KINDS): (inputs, material) -> its plugin dict, before
# the normal map and the two-sided wrapper.
BSDFS: dict = {}


def _bsdf(*kinds: str):
    def register(fn):
        for kind in kinds:
            BSDFS[kind] = fn
        return fn

    return register


@_bsdf("diffuse")
def _diffuse(inputs: Inputs, m: Material) -> dict:
    return {"type": "diffuse", "reflectance": inputs.colour(m)}


@_bsdf("emitter")
def _emitter_surface(inputs: Inputs, m: Material) -> dict:
    return {"type": "diffuse", "reflectance": rgb((0, 0, 0))}  # the light is the area emitter of its mesh


@_bsdf("plastic")
def _plastic(inputs: Inputs, m: Material) -> dict:
    if m.roughness == 0:  # smooth: equals Cycles' Principled at roughness 0 (within 0.1 %)
        return {"type": "plastic", "diffuse_reflectance": inputs.colour(m), "int_ior": coat_ior(m.specular)}
    # Rough: Mitsuba's roughplastic loses energy with roughness (30-90 % darker than Cycles' Principled at alpha
    # 0.3-0.5); its principled BSDF stays within 2-9 % of Cycles (tests/backends/test_blender.py).
    return {
        "type": "principled",
        "base_color": inputs.colour(m),
        "roughness": math.sqrt(m.roughness),
        "metallic": 0.0,
        "eta": coat_ior(m.specular),
    }


@_bsdf("conductor")
def _conductor(inputs: Inputs, m: Material) -> dict:
    rough = m.roughness > 0 or m.roughness_map is not None
    d = {"type": "roughconductor" if rough else "conductor", "material": "none", "specular_reflectance": rgb(m.color)}
    if rough:
        d.update(alpha=inputs.alpha(m), distribution="ggx")
    return d


@_bsdf("dielectric")
def _dielectric(inputs: Inputs, m: Material) -> dict:
    rough = m.roughness > 0 or m.roughness_map is not None
    d = {
        "type": "roughdielectric" if rough else "dielectric",
        "int_ior": m.ior,
        "ext_ior": m.ext_ior,
        "specular_transmittance": rgb(m.tint),
    }
    if rough:
        d.update(alpha=inputs.alpha(m), distribution="ggx")
    return d
