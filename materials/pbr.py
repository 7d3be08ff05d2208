"""glTF metallic-roughness materials as ours, by their dominant branch, with what could not be kept said.

A glTF material becomes one of our kinds (materials.spec), which sets its Booster class and whether the
ground truth sees through it:
- transmission >= 0.5 (KHR_materials_transmission): a dielectric (class 3) with the KHR_materials_ior index
  (1.5 by default), GGX alpha = roughness^2, and a per-interface tint: from KHR_materials_volume's attenuation
  over its thickness (two interfaces per wall), else the base colour;
- else metallic >= 0.5: a conductor (class 2) of the base colour;
- else roughness < 0.5: plastic (class 1: a glossy coat over the base colour or its texture);
- else diffuse (class 0) of the base colour or its texture.
Base colour textures (the image inside the file, times baseColorFactor) and normal maps (normalTexture, with
its scale) are rendered, and so is the metallic-roughness texture's roughness on metals and transmissive
surfaces (a RoughnessMap of kind image). alphaMode MASK is a cut-out (the base colour's alpha times its factor
against alphaCutoff, texel by texel: materials.spec.AlphaMap) and BLEND a coverage (a see-through film of the
factor's alpha, class 3, or the texture's alpha blended and labelled at 0.5), in both renderers and the labels.
KHR_materials_specular's specularFactor scales a plastic's coat reflectance (materials.spec.coat_ior), as
Blender's importer maps it to the Specular IOR Level. KHR_texture_transform moves the material's UVs (see
uv_transform). What is not rendered as the file says is listed in the notes (scene.info.assets):
metallic-roughness textures on other surfaces and transmission and specular textures are taken at their mean
(and metalness always decides the kind as a whole), textures whose transform differs from the first's take
the first's; emission and a specular colour are left out.
"""

from __future__ import annotations

import copy
import functools
import io

import numpy as np

from clearstereo.colour import srgb_to_linear
from clearstereo.gltf import NO_MATERIAL, Gltf, GltfError
from clearstereo.materials.spec import AlphaMap, BumpMap, Material, RoughnessMap, Texture, material_class
from clearstereo.materials.textures import gltf_image

TRANSMISSIVE, METALLIC, GLOSSY = 0.5, 0.5, 0.5  # the dominant-branch thresholds (factor x texture mean)
MAX_TEXTURE = 4096
NO_MATERIAL_NOTE = "no material in the file: glTF's default (white, metallic 1, roughness 1), a rough metal (class 2)"


def _image_index(g: Gltf, info: dict, where: str) -> int:
    textures = g.doc.get("textures", [])
    t = textures[info["index"]]
    if "source" not in t:
        raise GltfError(f"{g.path}: {where}: texture {info['index']} has no PNG/JPEG source")
    return int(t["source"])


def _image(g: Gltf, index: int, mode: str = "RGB") -> np.ndarray:
    return gltf_image(str(g.path), index, mode=mode)


def _resolution(g: Gltf, index: int) -> int:
    from PIL import Image

    w, h = Image.open(io.BytesIO(g.image_bytes(index)[0])).size
    return int(min(max(2 ** int(np.ceil(np.log2(max(w, h, 8)))), 8), MAX_TEXTURE))


def gltf_material(g: Gltf, index: int) -> tuple[Material, list[str]]:
    """Our material for glTF material `index` (NO_MATERIAL: glTF's default material), and the notes on what
    of it is not rendered as the file says. Worked out once per file and material (its images are decoded
    for their means): every placement of an asset gets a copy."""
    mat, notes = _cached(str(g.path.resolve()), g.path.stat().st_mtime_ns, index)
    return copy.deepcopy(mat), list(notes)


@functools.lru_cache(maxsize=64)
def _cached(resolved: str, mtime_ns: int, index: int) -> tuple[Material, tuple[str, ...]]:
    from clearstereo.gltf import read_gltf

    mat, notes = _material(read_gltf(resolved), index)
    return mat, tuple(notes)


def _material(g: Gltf, index: int) -> tuple[Material, list[str]]:
    m = {} if index == NO_MATERIAL else g.doc["materials"][index]
    where = "the default material" if index == NO_MATERIAL else f"materials[{index}] ({m.get('name', 'unnamed')})"
    pbr = m.get("pbrMetallicRoughness", {})
    ext = m.get("extensions", {})
    notes = [NO_MATERIAL_NOTE] if index == NO_MATERIAL else []
    base = np.asarray(pbr.get("baseColorFactor", (1.0, 1.0, 1.0, 1.0))[:3], dtype=np.float64)
    metallic, rough = float(pbr.get("metallicFactor", 1.0)), float(pbr.get("roughnessFactor", 1.0))
    rough_map = None
    if "metallicRoughnessTexture" in pbr:
        image = _image_index(g, pbr["metallicRoughnessTexture"], where)
        mr = _image(g, image).reshape(-1, 3).mean(0)
        rough_map = RoughnessMap(
            kind="image", path=str(g.path), image=image, high=min(max(rough, 1e-3), 1.0), resolution=_resolution(g, image)
        )
        rough, metallic = rough * float(mr[1]), metallic * float(mr[2])  # glTF: roughness in G, metallic in B
    transmission = float(ext.get("KHR_materials_transmission", {}).get("transmissionFactor", 0.0))
    if "transmissionTexture" in ext.get("KHR_materials_transmission", {}):
        info = ext["KHR_materials_transmission"]["transmissionTexture"]
        transmission *= float(_image(g, _image_index(g, info, where))[..., 0].mean())  # red channel
        notes.append("transmissionTexture: taken at its mean")
    texture, bump = _texture(g, pbr, base, where, notes), _normal_map(g, m, where, notes)
    notes += _left_out(m, ext)
    alpha = float(np.clip(rough, 0.0, 1.0)) ** 2  # glTF roughness is perceptual; ours is the GGX alpha
    mean_base = base * (np.asarray(texture_mean(texture)) if texture is not None else 1.0)
    if transmission >= TRANSMISSIVE:
        ior = float(ext.get("KHR_materials_ior", {}).get("ior", 1.5))
        if not 1.0 < ior < 4.0:
            raise GltfError(f"{g.path}: {where}: KHR_materials_ior {ior}; expected 1 < ior < 4")
        volume = ext.get("KHR_materials_volume", {})
        thickness, distance = float(volume.get("thicknessFactor", 0.0)), float(volume.get("attenuationDistance", np.inf))
        if thickness > 0 and np.isfinite(distance):
            colour = np.asarray(volume.get("attenuationColor", (1.0, 1.0, 1.0)), dtype=np.float64)
            tint = np.clip(colour, 1e-6, 1.0) ** (thickness / (2.0 * distance))
        else:
            tint = mean_base
        if texture is not None:
            notes.append("baseColorTexture: a transmissive surface takes its mean as tint")
        if m.get("alphaMode", "OPAQUE") != "OPAQUE":
            notes.append(f"alphaMode {m['alphaMode']}: a transmissive surface is drawn and labelled whole")
        if float(ext.get("KHR_materials_specular", {}).get("specularFactor", 1.0)) != 1.0:
            notes.append("KHR_materials_specular: left out on a transmissive surface (its Fresnel follows the IOR)")
        return Material(kind="dielectric", ior=ior, roughness=alpha, tint=_rgb(tint), bump_map=bump, roughness_map=rough_map), notes
    cover = _coverage(g, m, pbr, where, notes)
    specular = _specular(g, ext, where, notes)
    if metallic >= METALLIC:
        if texture is not None:
            notes.append("baseColorTexture: a metal takes its mean colour")
        return Material(kind="conductor", color=_rgb(mean_base), roughness=alpha, bump_map=bump, roughness_map=rough_map, **cover), notes
    if rough_map is not None:
        notes.append("metallicRoughnessTexture: a non-metal takes its mean roughness")
    if rough < GLOSSY:
        return Material(
            kind="plastic", color=_rgb(base), texture=texture, roughness=alpha, bump_map=bump, specular=specular, **cover
        ), notes
    if specular != 1.0:
        notes.append("KHR_materials_specular: a rough surface is drawn as Lambert diffuse (no coat to scale)")
    return Material(kind="diffuse", color=_rgb(base), texture=texture, bump_map=bump, **cover), notes


def _coverage(g: Gltf, m: dict, pbr: dict, where: str, notes: list) -> dict:
    """Material fields for glTF's alphaMode: {} (OPAQUE), a constant alpha, or an AlphaMap of the base colour
    texture's alpha channel."""
    mode = m.get("alphaMode", "OPAQUE")
    factor = float(pbr.get("baseColorFactor", (1.0, 1.0, 1.0, 1.0))[3])
    if mode not in ("MASK", "BLEND"):
        return {}
    cutoff = float(m.get("alphaCutoff", 0.5)) if mode == "MASK" else None
    if cutoff is not None and not 0.0 <= cutoff <= 1.0:
        raise GltfError(f"{g.path}: {where}: alphaCutoff {cutoff}; expected 0..1")
    if "baseColorTexture" in pbr:
        image = _image_index(g, pbr["baseColorTexture"], where)
        return {
            "alpha_map": AlphaMap(
                path=str(g.path),
                image=image,
                factor=min(max(factor, 0.0), 1.0),
                cutoff=cutoff,
                filter="nearest" if cutoff is not None else "bilinear",
            )
        }
    if cutoff is not None:  # a constant against the cutoff: all there or nothing
        return {} if factor >= cutoff else {"alpha": 0.0}
    if factor >= 1.0:
        return {}
    notes.append(f"alphaMode BLEND: a film of alpha {factor:.3g}, labelled transparent (class 3)")
    return {"alpha": min(max(factor, 0.0), 1.0)}


def _specular(g: Gltf, ext: dict, where: str, notes: list) -> float:
    """KHR_materials_specular's specularFactor (times its texture's mean alpha): the coat's F0 scale."""
    spec = ext.get("KHR_materials_specular")
    if spec is None:
        return 1.0
    factor = float(spec.get("specularFactor", 1.0))
    if "specularTexture" in spec:
        factor *= float(_image(g, _image_index(g, spec["specularTexture"], where), "RGBA")[..., 3].mean())
        notes.append("KHR_materials_specular: specularTexture taken at its mean")
    if "specularColorTexture" in spec or any(abs(c - 1.0) > 1e-6 for c in spec.get("specularColorFactor", (1.0, 1.0, 1.0))):
        notes.append("KHR_materials_specular: the specular colour is left out (white)")
    return round(min(max(factor, 0.0), 10.0), 6)


def _texture(g: Gltf, pbr: dict, base, where: str, notes: list) -> Texture | None:
    """The base colour texture (times its factor), on the first UV set."""
    if "baseColorTexture" not in pbr:
        return None
    info = pbr["baseColorTexture"]
    image = _image_index(g, info, where)
    texture = Texture(kind="image", path=str(g.path), image=image, factor=tuple(float(c) for c in base), resolution=_resolution(g, image))
    if info.get("texCoord", 0) != 0:
        notes.append("baseColorTexture: reads TEXCOORD_0, the file asks for another set")
    return texture


def _normal_map(g: Gltf, m: dict, where: str, notes: list) -> BumpMap | None:
    """The tangent-space normal texture with its scale (kept within 0-5)."""
    if "normalTexture" not in m:
        return None
    info = m["normalTexture"]
    image = _image_index(g, info, where)
    strength = float(info.get("scale", 1.0))
    if not 0.0 < strength <= 5.0:
        notes.append(f"normalTexture: scale {strength} taken as {min(max(strength, 1e-3), 5.0)}")
        strength = min(max(strength, 1e-3), 5.0)
    bump = BumpMap(kind="image", path=str(g.path), image=image, strength=strength, resolution=_resolution(g, image))
    if info.get("texCoord", 0) != 0:
        notes.append("normalTexture: reads TEXCOORD_0, the file asks for another set")
    return bump


TEXTURE_SLOTS = ("baseColorTexture", "normalTexture", "metallicRoughnessTexture")  # the ones drawn, first decides


def _texture_infos(m: dict) -> dict[str, dict]:
    """The material's drawn textureInfos, in TEXTURE_SLOTS order (the first is the one whose transform is used)."""
    pbr = m.get("pbrMetallicRoughness", {})
    holder = {"baseColorTexture": pbr, "normalTexture": m, "metallicRoughnessTexture": pbr}
    return {k: holder[k][k] for k in TEXTURE_SLOTS if k in holder[k]}


def _transform(info: dict) -> np.ndarray:
    """KHR_texture_transform's matrix (translation x rotation x scale, in glTF's UV frame); identity without one."""
    t = info.get("extensions", {}).get("KHR_texture_transform", {})
    (ox, oy), r, (sx, sy) = t.get("offset", (0.0, 0.0)), float(t.get("rotation", 0.0)), t.get("scale", (1.0, 1.0))
    c, s = np.cos(r), np.sin(r)  # the spec's GLSL mat3 is column-major: rows (c, -s), (s, c)
    return np.array([[1, 0, ox], [0, 1, oy], [0, 0, 1]]) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.diag([sx, sy, 1.0])


def uv_transform(g: Gltf, index: int) -> np.ndarray | None:
    """The KHR_texture_transform applied to the UVs of material `index`'s triangles (3x3, glTF's UV frame), or
    None: the transform of its first drawn texture (base colour, normal, metallic-roughness), so that every
    renderer and the labels read the texture where the file puts it."""
    if index == NO_MATERIAL:
        return None
    first = next(iter(_texture_infos(g.doc["materials"][index]).values()), None)
    if first is None or "KHR_texture_transform" not in first.get("extensions", {}):
        return None
    return _transform(first)


def _left_out(m: dict, ext: dict) -> list[str]:
    """What of the material is not rendered, in the notes scene.info records."""
    notes = []
    infos = _texture_infos(m)
    first = next(iter(infos.values()), None)
    for slot, info in infos.items():
        if not np.allclose(_transform(info), _transform(first)):
            notes.append(f"{slot}: its KHR_texture_transform differs from the first texture's, whose transform it takes")
    if "emissiveTexture" in m:
        notes.append("emissiveTexture: emission is not rendered")
    if any(c > 0 for c in m.get("emissiveFactor", (0, 0, 0))) and "emissiveTexture" not in m:
        notes.append("emissiveFactor: emission is not rendered")
    return notes


def texture_mean(texture: Texture) -> tuple[float, float, float]:
    """The mean linear colour of a glTF image texture (before its factor)."""
    img = gltf_image(texture.path, texture.image)
    return tuple(float(c) for c in srgb_to_linear(img).reshape(-1, 3).mean(0))


def describe(g: Gltf, index: int) -> dict:
    """What glTF material `index` became: for scene.info.assets."""
    mat, notes = gltf_material(g, index)
    name = "default" if index == NO_MATERIAL else g.doc["materials"][index].get("name", f"material {index}")
    return {"index": index, "name": name, "kind": mat.kind, "class": material_class(mat), "notes": notes}


def _rgb(c) -> tuple[float, float, float]:
    return tuple(round(float(v), 6) for v in np.clip(c, 0.0, 1.0))
