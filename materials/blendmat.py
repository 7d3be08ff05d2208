"""A Blender material's Booster class and our material for it, from its node tree (as `scenes.worlds.blendfile` reads it).

The surface shader linked to the active Material Output decides, by its dominant branch:
- Principled BSDF: transmission >= 0.5 -> dielectric (class 3, seen through by the labels) with its IOR and
  base colour as tint; else metallic >= 0.5 -> conductor (class 2) of the base colour; else, while roughness
  < 0.5 (or a coat >= 0.5), a plastic coat over the base colour or its image (class 1), else diffuse (class 0:
  at that roughness Cycles' Principled is closer to Lambert than to Mitsuba's rough plastic, bench/backend_agreement.py);
- Glass and Refraction BSDF -> dielectric (3); Glossy/Anisotropic BSDF -> conductor (2); Diffuse BSDF -> diffuse
  (0); Emission -> emitter;
- Mix Shader: the branch its factor weighs more (a Fresnel or Layer Weight factor: the first, as at normal
  incidence); Add Shader: the more specular branch (dielectric > conductor > plastic > diffuse), an Emission
  added to a surface being that surface.
An input driven by an image texture counts at the image's mean. Anything else cannot be classified: one line
naming the material and node, unless the config's override table (`scene.world.materials`, fnmatch patterns of
material names -> a material kind or a template of the library) names it.

The Blender backend renders the file's own materials; the material made here is what the Mitsuba backend draws.
The Principled Alpha is kept (a constant: a see-through film, class 3; an image texture's Alpha output: a
cut-out the labels pass through where it is below 0.5), and its Specular IOR Level scales a plastic's coat.
Images may be read through a Mapping node of the UV map (one per material: the record's `uv_transform`
moves the part's UVs, `materials.blendtree`). Where it is not what Cycles renders (mixtures, partial
metalness or transmission, coats, alpha on glass, a specular tint, emission on a surface, textures other than
an sRGB base colour image, a normal map image, an alpha image, or a metal's or glass's roughness image), the
record says why in `mitsuba` and backends that draw our material rather than the file's (Mitsuba) refuse the
scene with that line (render.backends.world_refusal); nothing is silently replaced.
"""

from __future__ import annotations

import fnmatch
import math

from clearstereo.materials.blendtree import EXACT, Tree, Unclassified, image_file, uv_transform
from clearstereo.materials.pbr import GLOSSY, METALLIC, TRANSMISSIVE  # one dominant-branch rule for glTF and Blender
from clearstereo.materials.spec import MATERIAL_KINDS, PLASTIC_IOR, AlphaMap, BumpMap, Material, RoughnessMap, Texture, material_class

__all__ = ["EXACT", "Unclassified", "blend_material", "override_for"]

SPECULARITY = {"dielectric": 3, "conductor": 2, "plastic": 1, "diffuse": 0, "emitter": -1}


def _principled(t: Tree, node: str) -> Material:
    rgb, tex = t.colour(node, "Base Color")
    metallic = t.scalar(node, "Metallic", 0.0)
    transmission = t.scalar(node, "Transmission Weight", 0.0)
    rough = t.scalar(node, "Roughness", 0.5)
    ior = t.scalar(node, "IOR", 1.5)
    coat = t.scalar(node, "Coat Weight", 0.0)
    cover = _coverage(t, node)
    emission = t.scalar(node, "Emission Strength", 0.0)
    for w, name in ((metallic, "metallic"), (transmission, "transmission")):
        if EXACT < w < 1 - EXACT:
            t.refuse(f"{name} {w:.3g} (a mixture)")
    if coat > EXACT:
        t.refuse(f"coat weight {coat:.3g}")
    if emission > 0 and max(t.colour(node, "Emission Color")[0]) > 0:
        t.refuse("emission on a surface")
    alpha_ggx = min(max(rough, 0.0), 1.0) ** 2  # Blender's roughness slider is sqrt(GGX alpha)
    bump = _normal_map(t, node)
    if transmission >= TRANSMISSIVE and metallic < METALLIC:
        if cover:
            t.refuse("alpha on glass (drawn and labelled whole)")
        if tex is not None:
            t.refuse("a textured base colour on glass (its tint is taken at the image's mean)")
        return Material(
            kind="dielectric", ior=min(max(ior, 1.0001), 3.99), tint=rgb, roughness=alpha_ggx,
            roughness_map=_roughness_map(t, node), bump_map=bump,
        )  # fmt: skip
    if metallic >= METALLIC:
        if tex is not None:
            t.refuse("a textured metal colour (taken at the image's mean)")
        return Material(kind="conductor", color=rgb, roughness=alpha_ggx, roughness_map=_roughness_map(t, node), bump_map=bump, **cover)
    if t.input(node, "Roughness").get("link"):
        t.refuse("roughness image on a non-metal (taken at its mean)")
    texture = None
    if tex is not None:
        path = image_file(t, tex, "base colour", ("sRGB",))
        texture = Texture(kind="image", path=path) if path else None
    if rough < GLOSSY or coat >= 0.5:
        specular = _specular_level(t, node, ior)
        return Material(kind="plastic", color=rgb, texture=texture, roughness=alpha_ggx, bump_map=bump, specular=specular, **cover)
    return Material(kind="diffuse", color=rgb, texture=texture, bump_map=bump, **cover)


def _specular_level(t: Tree, node: str, ior: float) -> float:
    """Our plastic's coat scale for the Principled IOR and Specular IOR Level: Cycles reflects F0(IOR) x 2 x
    level at normal incidence, which materials.spec.coat_ior gives back as the coat's index."""
    level = t.scalar(node, "Specular IOR Level", 0.5)
    tint = t.colour(node, "Specular Tint")[0] if "Specular Tint" in t.nodes[node]["inputs"] else (1.0, 1.0, 1.0)
    if max(abs(c - 1.0) for c in tint) > EXACT:
        t.refuse("a specular tint (the coat is drawn white)")
    f0 = ((ior - 1) / (ior + 1)) ** 2 * 2 * max(level, 0.0)
    return round(min(f0 / ((PLASTIC_IOR - 1) / (PLASTIC_IOR + 1)) ** 2, 10.0), 6)


ALPHA_FILTERS = {"Closest": "nearest", "Linear": "bilinear"}


def _coverage(t: Tree, node: str) -> dict:
    """Material fields for the Principled Alpha: {} (1), a constant alpha (0 snapped within EXACT), or an
    AlphaMap of an image texture's Alpha output (a cut-out where the labels are concerned)."""
    s = t.input(node, "Alpha")
    if "link" not in s or s["link"][1] != "Alpha":
        a = t.scalar(node, "Alpha", 1.0)  # a constant, or an image's colour taken at its mean (refused)
        return {} if a >= 1 - EXACT else {"alpha": 0.0 if a <= EXACT else round(a, 6)}
    src = s["link"][0]
    tex = t.image_node(src)
    if tex is None:
        raise t.unclassified(src, "drives the Alpha of a Principled BSDF; only constants and an image's Alpha are read")
    path = image_file(t, tex, "alpha", None)
    if tex.get("interpolation") not in ALPHA_FILTERS:
        t.refuse(
            f"alpha image {tex['image'].get('name')!r} with {tex.get('interpolation')} interpolation (Closest or Linear are drawn alike)"
        )
    if tex.get("extension", "REPEAT") != "REPEAT":
        t.refuse(f"alpha image {tex['image'].get('name')!r} with extension {tex.get('extension')} (only REPEAT is drawn alike)")
    if path is None:
        return {}
    return {"alpha_map": AlphaMap(path=path, filter=ALPHA_FILTERS.get(tex.get("interpolation"), "bilinear"))}


def _roughness_map(t: Tree, node: str) -> RoughnessMap | None:
    s = t.input(node, "Roughness")
    if "link" not in s:
        return None
    tex = t.nodes[s["link"][0]]
    if s["link"][1] != "Color":
        t.refuse(f"roughness from the {s['link'][1]!r} output of an image (only its colour is read)")
        return None
    path = image_file(t, tex, "roughness", ("Non-Color", "Linear Rec.709"))
    return RoughnessMap(kind="image", path=path, high=1.0) if path else None


def _normal_map(t: Tree, node: str) -> BumpMap | None:
    s = t.input(node, "Normal")
    if "link" not in s:
        return None
    src = s["link"][0]
    n = t.nodes[src]
    if n["type"] != "ShaderNodeNormalMap" or n.get("space") != "TANGENT":
        t.refuse(f"normal from node {src!r} (only a tangent-space Normal Map of an image is read)")
        return None
    colour = n["inputs"].get("Color", {})
    strength = n["inputs"].get("Strength", {}).get("value", 1.0)
    if "link" not in colour or t.nodes[colour["link"][0]]["type"] != "ShaderNodeTexImage":
        t.refuse(f"normal map {src!r} without an image texture")
        return None
    path = image_file(t, t.nodes[colour["link"][0]], "normal map", ("Non-Color",))
    if path is None or not 0 < float(strength) <= 5:
        if path is not None:
            t.refuse(f"normal map strength {strength}")
        return None
    return BumpMap(kind="image", path=path, strength=float(strength))


def _simple(t: Tree, node: str, kind: str) -> Material:
    rgb, tex = t.colour(node, "Color")
    rough = t.scalar(node, "Roughness", 0.0) if "Roughness" in t.nodes[node]["inputs"] else 0.0
    if tex is not None and kind != "diffuse":
        t.refuse(f"a textured colour on a {kind} (taken at the image's mean)")
    if kind == "diffuse":
        if rough > EXACT:
            t.refuse(f"diffuse roughness {rough:.3g} (Oren-Nayar; Mitsuba's is Lambert)")
        path = image_file(t, tex, "diffuse colour", ("sRGB",)) if tex is not None else None
        return Material(kind="diffuse", color=rgb, texture=Texture(kind="image", path=path) if path else None)
    if kind == "emitter":
        strength = t.scalar(node, "Strength", 1.0)
        t.refuse("an emissive surface (Cycles lights both faces, Mitsuba's area emitter the front one)")
        return Material(kind="emitter", color=tuple(c * strength for c in rgb))
    if kind == "conductor":
        if abs(t.scalar(node, "Anisotropy", 0.0)) > EXACT:
            t.refuse("anisotropic reflection")
        return Material(kind="conductor", color=rgb, roughness=rough**2)
    ior = t.scalar(node, "IOR", 1.5)
    if t.nodes[node]["type"] == "ShaderNodeBsdfRefraction":
        t.refuse("Refraction BSDF (refraction without reflection)")
    return Material(kind="dielectric", tint=rgb, ior=min(max(ior, 1.0001), 3.99), roughness=rough**2)


SHADERS = {
    "ShaderNodeBsdfPrincipled": _principled,
    "ShaderNodeBsdfDiffuse": lambda t, n: _simple(t, n, "diffuse"),
    "ShaderNodeBsdfGlossy": lambda t, n: _simple(t, n, "conductor"),
    "ShaderNodeBsdfAnisotropic": lambda t, n: _simple(t, n, "conductor"),
    "ShaderNodeBsdfGlass": lambda t, n: _simple(t, n, "dielectric"),
    "ShaderNodeBsdfRefraction": lambda t, n: _simple(t, n, "dielectric"),
    "ShaderNodeEmission": lambda t, n: _simple(t, n, "emitter"),
}
FRESNEL_FACTORS = ("ShaderNodeFresnel", "ShaderNodeLayerWeight")


def _shader(t: Tree, node: str, where: str) -> Material:
    n = t.nodes[node]
    if n["mute"]:
        raise t.unclassified(node, "muted")
    if n["type"] in SHADERS:
        return SHADERS[n["type"]](t, node)
    if n["type"] == "ShaderNodeMixShader":
        fac = n["inputs"].get("Fac", {})
        shaders = [k for k in n["inputs"] if k.startswith("Shader")]
        if len(shaders) != 2:
            raise t.unclassified(node, "a Mix Shader without two shader inputs")
        if "link" in fac:
            if t.nodes[fac["link"][0]]["type"] not in FRESNEL_FACTORS:
                raise t.unclassified(fac["link"][0], "drives a Mix Shader's factor; only constants, Fresnel and Layer Weight are read")
            pick, w = 0, None
        else:
            w = float(fac["value"])
            pick = 1 if w > 0.5 else 0
        if w is None or EXACT < w < 1 - EXACT:
            t.refuse(f"Mix Shader {node!r} (a blend of two shaders)")
        return _branch(t, node, shaders[pick], where)
    if n["type"] == "ShaderNodeAddShader":
        shaders = [k for k in n["inputs"] if k.startswith("Shader")]
        got = [_branch(t, node, k, where) for k in shaders]
        t.refuse(f"Add Shader {node!r} (a sum of two shaders)")
        return max(got, key=lambda m: SPECULARITY[m.kind])
    raise t.unclassified(node, "not a shader whose class can be told (Principled, Glass, Refraction, Glossy, Diffuse, Emission, Mix, Add)")


def _branch(t: Tree, node: str, ident: str, where: str) -> Material:
    s = t.nodes[node]["inputs"][ident]
    if "link" not in s:  # an unlinked shader input renders black
        return Material(kind="diffuse", color=(0.0, 0.0, 0.0))
    return _shader(t, s["link"][0], where)


def _surface(name: str, tree: dict | None) -> tuple[Material, list[str], str, list | None]:
    """(our material, what it does not hold of the file's, where it came from, the UV transform its images are read through)."""
    if tree is None:  # a material without nodes, or triangles without a material: Cycles' default grey
        return Material(kind="diffuse", color=(0.8, 0.8, 0.8)), [], "no node tree: Blender's default grey", None
    t = Tree(name, tree)
    out = tree["output"]
    if out is None:
        raise Unclassified(f"material {name!r}: no active Material Output node")
    surface = t.nodes[out]["inputs"].get("Surface", {})
    if "link" not in surface:
        return Material(kind="diffuse", color=(0.0, 0.0, 0.0)), [], "Surface not linked: black", None
    if t.nodes[out]["inputs"].get("Volume", {}).get("link"):
        t.refuse("a volume shader")
    if t.nodes[out]["inputs"].get("Displacement", {}).get("link"):
        t.refuse("displacement")
    src = surface["link"][0]
    m = _shader(t, src, name)
    mapping = uv_transform(t)
    return m, t.refusals, f"node tree: {t.nodes[src]['type']} {src!r}", mapping


def override_for(name: str, overrides: dict[str, str]) -> tuple[str, str] | None:
    """(pattern, value) of the first override whose fnmatch pattern matches `name`."""
    for pattern, value in overrides.items():
        if fnmatch.fnmatchcase(name, pattern):
            return pattern, value
    return None


def blend_material(
    name: str, tree: dict | None, overrides: dict[str, str], library: dict[str, dict], rng
) -> tuple[Material, dict, list[str]]:
    """Our material for Blender material `name`, its record (class, kind, where it came from, and whether a
    backend drawing our material, not the file's, draws it as Cycles renders it: `translation`) and what our
    material does not hold of the file's (empty: nothing). Unclassifiable trees raise Unclassified unless
    overridden."""
    hit = override_for(name, overrides)
    if hit is not None:
        pattern, value = hit
        if value in MATERIAL_KINDS:
            m = Material(kind=value)
        else:
            from clearstereo.materials.library import material_rand

            m = material_rand(rng, library[value], f"scene.world.materials.{pattern}")
        record, refusals = {"from": f"override {pattern!r} -> {value}", "translation": f"the override {value!r}"}, []
    else:
        m, refusals, source, mapping = _surface(name, tree)
        record = {"from": source, "translation": "as Cycles" if not refusals else "not as Cycles: " + "; ".join(refusals)}
        if mapping is not None:  # the 2x3 affine map of the UVs the images are read through (a Mapping node)
            record["uv_transform"] = mapping
    record = {"kind": m.kind, "class": material_class(m), "transparent": m.transparent, **record}
    if m.kind == "dielectric":
        record["ior"] = round(m.ior, 6)
    if m.alpha < 1.0:
        record["alpha"] = m.alpha  # a film (class 3), or nothing (0)
    if m.alpha_map is not None:
        record["cut_out"] = m.alpha_map.path
    if not math.isfinite(m.roughness):
        raise Unclassified(f"material {name!r}: roughness is not finite")
    return m, record, refusals
