"""Our materials as Mitsuba BSDF plugin dicts: one per material kind (`BSDFS`), before the normal map and the
two-sided wrapper the backend adds."""

from __future__ import annotations

import math

from clearstereo.materials.spec import Material, coat_ior


def rgb(c) -> dict:
    return {"type": "rgb", "value": [float(v) for v in c]}


# One BSDF per material kind (materials.spec.MATERIAL_KINDS): (backend, material) -> its plugin dict, before
# the normal map and the two-sided wrapper.
BSDFS: dict = {}


def _bsdf(*kinds: str):
    def register(fn):
        for kind in kinds:
            BSDFS[kind] = fn
        return fn

    return register


@_bsdf("diffuse")
def _diffuse(be, m: Material) -> dict:
    return {"type": "diffuse", "reflectance": be._texture_orrgb(m)}


@_bsdf("emitter")
def _emitter_surface(be, m: Material) -> dict:
    return {"type": "diffuse", "reflectance": rgb((0, 0, 0))}  # the light is the area emitter of its mesh


@_bsdf("plastic")
def _plastic(be, m: Material) -> dict:
    if m.roughness == 0:  # smooth: equals Cycles' Principled at roughness 0 (within 0.1 %)
        return {"type": "plastic", "diffuse_reflectance": be._texture_orrgb(m), "int_ior": coat_ior(m.specular)}
    # Rough: Mitsuba's roughplastic loses energy with roughness (30-90 % darker than Cycles' Principled at alpha
    # 0.3-0.5); its principled BSDF stays within 2-9 % of Cycles (tests/test_blender.py).
    return {
        "type": "principled",
        "base_color": be._texture_orrgb(m),
        "roughness": math.sqrt(m.roughness),
        "metallic": 0.0,
        "eta": coat_ior(m.specular),
    }


@_bsdf("conductor")
def _conductor(be, m: Material) -> dict:
    rough = m.roughness > 0 or m.roughness_map is not None
    d = {"type": "roughconductor" if rough else "conductor", "material": "none", "specular_reflectance": rgb(m.color)}
    if rough:
        d.update(alpha=be._alpha(m), distribution="ggx")
    return d


@_bsdf("dielectric")
def _dielectric(be, m: Material) -> dict:
    rough = m.roughness > 0 or m.roughness_map is not None
    d = {
        "type": "roughdielectric" if rough else "dielectric",
        "int_ior": m.ior,
        "ext_ior": m.ext_ior,
        "specular_transmittance": rgb(m.tint),
    }
    if rough:
        d.update(alpha=be._alpha(m), distribution="ggx")
    return d
