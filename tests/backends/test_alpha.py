"""Alpha: cut-outs the labels pass through texel by texel, see-through films labelled transparent, in both
renderers; and a plastic's specular level (glTF KHR_materials_specular, Blender's Specular IOR Level)."""

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.blendmat import blend_material
from clearstereo.materials.spec import PLASTIC_IOR, AlphaMap, Material, coat_ior, material_class
from clearstereo.materials.surface_maps import alpha_image, opacity_at
from clearstereo.scenes.description.scene import Environment, Shape

# a 4x4 alpha checker (row 0 at the top, v = 1): where it is 0 the front plane has a hole
CHECKER = np.indices((4, 4)).sum(0) % 2 == 0
FRONT, BACK = (1.17, 0.85), (6.0, 4.5)  # no pixel-centre ray on an edge or texel border


def _alpha_png(path, alpha=CHECKER):
    from PIL import Image

    rgba = np.zeros((*alpha.shape, 4), np.uint8)
    rgba[..., :3] = 90
    rgba[..., 3] = np.where(alpha, 255, 0)
    Image.fromarray(rgba, "RGBA").save(path)
    return str(path)


def _scene(front: Material, back: bool = True, r=None):
    objects = [(Shape("quad", {"size": FRONT}), "front", facing_camera(1.0))]
    if back:
        objects.append((Shape("quad", {"size": BACK}), "matte", facing_camera(2.0)))
    return make_scene(
        objects,
        materials={"front": front, "matte": Material(kind="diffuse", color=(0.6, 0.6, 0.6))},
        r=r or rig(width=64, height=48, f=50.0, baseline=0.12),  # no right-view line through a texel border
        env=Environment(kind="constant", color=(1.0, 1.0, 1.0), intensity=1.0),
    )


def _front_solid(x, y, mapping=None):
    """Closed form: is the camera-frame point (x, y) of the front plane (z = 1) on a solid texel? The quad's
    local frame is the camera's with y and z flipped, its UVs 0..1 across it (then moved by `mapping`, 2x3,
    the image repeating)."""
    sx, sy = FRONT[0] / 2, FRONT[1] / 2
    u, v = (x + sx) / FRONT[0], (-y + sy) / FRONT[1]
    if mapping is not None:
        u, v = (np.asarray(mapping) @ np.stack([u, v, np.ones_like(u)]))[:2]
    inside = (np.abs(x) <= sx) & (np.abs(y) <= sy)
    col = np.floor((u % 1.0) * 4).astype(int) % 4
    row = np.floor((1 - v % 1.0) * 4).astype(int) % 4
    return inside & CHECKER[row, col]


def test_a_cut_out_is_passed_through_texel_by_texel_in_every_label(tmp_path):
    am = AlphaMap(path=_alpha_png(tmp_path / "a.png"), cutoff=0.5, filter="nearest")
    scene = _scene(Material(kind="diffuse", color=(0.1, 0.1, 0.1), alpha_map=am))
    gt = compute_ground_truth(scene)
    r = scene.rig
    o, d = r.pixel_rays("left")
    solid = _front_solid(d[:, 0], d[:, 1]).reshape(r.height, r.width)  # d has camera-z 1: the hit at z = 1 is d
    back = np.abs(d[:, 0] * 2) <= BACK[0] / 2
    assert solid.sum() > 100 and (~solid).sum() > 100
    want = np.where(solid, 1.0, 2.0)
    assert np.abs(gt.disp_left - r.fx * r.baseline / want).max() <= 1e-4 and back.all()
    assert np.array_equal(gt.instance_left, np.where(solid, 1, 2))
    assert np.array_equal(gt.class_left, np.zeros_like(gt.class_left))  # both diffuse: class 0
    assert np.array_equal(gt.disp_left_behind, gt.disp_left)  # a hole is not glass: nothing behind it
    assert len(gt.layers_instance) == 1  # and no layer of its own
    # the right view sees the front plane's texels from its own position (x shifted by the baseline)
    _, dr = r.pixel_rays("right")
    solid_r = _front_solid(dr[:, 0] + r.baseline, dr[:, 1]).reshape(r.height, r.width)
    assert np.abs(gt.disp_right - r.fx * r.baseline / np.where(solid_r, 1.0, 2.0)).max() <= 1e-4
    # occlusion: a back-wall point seen through a hole from the left is hidden where the right camera's line to
    # it crosses a solid texel of the front plane (at half the way, z = 1)
    p = d * want.reshape(-1, 1)
    mid = (p + np.array([r.baseline, 0.0, 0.0])) / 2
    hidden = (want.reshape(-1) == 2.0) & _front_solid(mid[:, 0], mid[:, 1])
    px = r.fx * (p[:, 0] - r.baseline) / p[:, 2] + r.cx
    in_view = (px >= 0) & (px < r.width)
    assert np.array_equal(gt.occ_left.reshape(-1) == 255, in_view & ~hidden)
    assert hidden.sum() > 20


def test_a_film_is_transparent_and_seen_through(tmp_path):
    film = Material(kind="plastic", color=(0.1, 0.1, 0.1), alpha=0.4)
    assert (material_class(film), film.transparent) == (3, True)
    gt = compute_ground_truth(_scene(film))
    r = _scene(film).rig
    on_front = gt.instance_left == 1
    assert on_front.sum() > 200
    assert np.array_equal(gt.class_left[on_front], np.full(on_front.sum(), 3, np.uint8))
    assert np.allclose(gt.disp_left[on_front], r.fx * r.baseline / 1.0, atol=1e-4)
    assert np.allclose(gt.disp_left_behind[on_front], r.fx * r.baseline / 2.0, atol=1e-4)
    assert np.array_equal(gt.layers_instance[1][on_front], np.full(on_front.sum(), 2, np.uint16))
    # alpha 0: nothing the labels see
    gone = compute_ground_truth(_scene(Material(kind="diffuse", alpha=0.0)))
    assert (gone.instance_left == 2).all()


def test_opacity_lookup_is_the_renderers(tmp_path):
    """Nearest: the texel under the point; bilinear: texel centres at (i + 0.5) / n, repeating."""
    ramp = np.zeros((2, 4), bool)
    am = AlphaMap(path=_alpha_png(tmp_path / "r.png", ramp | np.array([[1, 0, 1, 0], [0, 0, 0, 0]], bool)), filter="bilinear")
    img = alpha_image(am)
    assert img.shape == (2, 4) and img[0, 0] == 1.0 and img[1, 0] == 0.0
    # row 0 (the top) is v in 0.5..1; its texel centres sit at u = 0.125, 0.375, ...
    uv = np.array(
        [[0.125, 0.75], [0.25, 0.75], [0.125, 0.5], [1.125, 0.75], [-1.0, 0.75]]
    )  # the last: between column 3 and, wrapped, column 0
    assert np.allclose(opacity_at(am, uv), [1.0, 0.5, 0.5, 1.0, 0.5], atol=1e-6)
    near = AlphaMap(path=am.path, filter="nearest", cutoff=0.5)
    assert np.allclose(opacity_at(near, uv[:3]), [1.0, 0.0, 0.0])


@pytest.mark.parametrize("backend", ["mitsuba", "blender"])
def test_renderers_draw_the_cut_out_the_labels_see(tmp_path, backend):
    """A black cut-out plane before a white sky: its holes are the sky's white, its texels black, exactly where
    the labels put them; a 0.4 film lets 60 % of the sky through."""
    if backend == "blender":
        pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")
    from clearstereo.render.backends import make_backend

    am = AlphaMap(path=_alpha_png(tmp_path / "a.png"), cutoff=0.5, filter="nearest")
    scene = _scene(Material(kind="diffuse", color=(0.0, 0.0, 0.0), alpha_map=am), back=False)
    gt = compute_ground_truth(scene)
    img = make_backend(backend, spp=16).render(scene, scene.world_meshes(), seed=0)["left"].mean(-1)
    inner = np.zeros_like(gt.instance_left, bool)  # pixels whose 3x3 neighbourhood has one label (no texel edge)
    lab = gt.instance_left.astype(int)
    inner[1:-1, 1:-1] = np.all(
        [lab[1 + i : lab.shape[0] - 1 + i, 1 + j : lab.shape[1] - 1 + j] == lab[1:-1, 1:-1] for i in (-1, 0, 1) for j in (-1, 0, 1)], 0
    )
    assert (inner & (lab == 1)).sum() > 100 and (inner & (lab == 0)).sum() > 100
    assert img[inner & (lab == 1)].max() < 0.05
    assert img[inner & (lab == 0)].min() > 0.9
    film = _scene(Material(kind="diffuse", color=(0.0, 0.0, 0.0), alpha=0.4), back=False)
    fgt = compute_ground_truth(film)
    fimg = make_backend(backend, spp=16).render(film, film.world_meshes(), seed=0)["left"].mean(-1)
    assert np.mean(fimg[fgt.instance_left == 1]) == pytest.approx(0.6, abs=0.05)


def _principled(**inputs):
    base = {"Base Color": [0.2, 0.3, 0.4, 1.0], "Metallic": 0.0, "Roughness": 0.2, "IOR": 1.5, "Alpha": 1.0}
    base.update(inputs)
    ins = {k: ({"name": k, "link": v["link"]} if isinstance(v, dict) else {"name": k, "value": v}) for k, v in base.items()}
    return {"type": "ShaderNodeBsdfPrincipled", "mute": False, "inputs": ins}


def _tree(bsdf, **extra):
    out = {"type": "ShaderNodeOutputMaterial", "mute": False, "inputs": {"Surface": {"name": "Surface", "link": ["BSDF", "BSDF"]}}}
    return {"output": "Out", "nodes": {"Out": out, "BSDF": bsdf, **extra}}


def test_blender_alpha_and_specular_level_are_kept(tmp_path):
    rng = np.random.default_rng(0)
    film, rec, _ = blend_material("film", _tree(_principled(Alpha=0.4)), {}, {}, rng)
    assert (film.kind, film.alpha, rec["class"], rec["transparent"], rec["translation"]) == ("plastic", 0.4, 3, True, "as Cycles")
    png = _alpha_png(tmp_path / "leaf.png")
    image = {"name": "leaf", "path": png, "packed": False, "colorspace": "sRGB", "source": "FILE", "mean": [0.3, 0.3, 0.3, 0.5]}
    tex = {"type": "ShaderNodeTexImage", "mute": False, "inputs": {}, "image": image, "interpolation": "Closest", "extension": "REPEAT"}
    leaf, rec, _ = blend_material("leaf", _tree(_principled(Alpha={"link": ["Tex", "Alpha"]}), Tex=tex), {}, {}, rng)
    assert leaf.alpha_map == AlphaMap(path=png, filter="nearest") and rec["class"] == 1 and rec["translation"] == "as Cycles"
    assert rec["cut_out"] == png
    # Cycles reflects F0(IOR) x 2 x level; our coat keeps that reflectance
    half, _, _ = blend_material("half", _tree(_principled(**{"Specular IOR Level": 0.25})), {}, {}, rng)
    f0 = lambda n: ((n - 1) / (n + 1)) ** 2  # noqa: E731
    assert f0(coat_ior(half.specular)) == pytest.approx(f0(1.5) * 0.5, rel=1e-5)
    assert coat_ior(1.0) == PLASTIC_IOR
    glass, rec, _ = blend_material("g", _tree(_principled(**{"Transmission Weight": 1.0, "Alpha": 0.5})), {}, {}, rng)
    assert glass.alpha == 1.0 and "alpha on glass" in rec["translation"]


def test_gltf_alpha_modes_and_specular(tmp_path):
    import json

    from glb import write_glb

    from clearstereo.gltf import read_gltf
    from clearstereo.materials.pbr import gltf_material

    path = write_glb(tmp_path / "a.glb")
    g = read_gltf(path)
    mats = g.doc["materials"]
    painted = mats[0]
    variants = [
        {**painted, "alphaMode": "MASK", "alphaCutoff": 0.3},
        {"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.25], "metallicFactor": 0, "roughnessFactor": 0.2}, "alphaMode": "BLEND"},
        {"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.25], "metallicFactor": 0, "roughnessFactor": 0.2}, "alphaMode": "MASK"},
        {
            "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0.2},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1, 0.5, 0.5]}},
        },
    ]
    g.doc["materials"] = mats + variants
    (tmp_path / "b.gltf").write_text(json.dumps({**g.doc, "buffers": [{"byteLength": len(g.buffers[0]), "uri": "b.bin"}]}))
    (tmp_path / "b.bin").write_bytes(g.buffers[0])
    g2 = read_gltf(tmp_path / "b.gltf")
    k = len(mats)
    mask, _ = gltf_material(g2, k)
    assert mask.alpha_map.cutoff == 0.3 and mask.alpha_map.image == 0 and mask.alpha_map.filter == "nearest"
    assert (alpha_image(mask.alpha_map) == 1.0).all()  # the test's PNG is opaque: all texels pass the cutoff
    film, notes = gltf_material(g2, k + 1)
    assert (film.alpha, material_class(film)) == (0.25, 3) and any("BLEND" in n for n in notes)
    gone, _ = gltf_material(g2, k + 2)
    assert gone.alpha == 0.0  # a constant below the cutoff: nothing there
    spec, notes = gltf_material(g2, k + 3)
    assert (spec.kind, spec.specular) == ("plastic", 0.5) and any("specular colour" in n for n in notes)
    f0 = lambda n: ((n - 1) / (n + 1)) ** 2  # noqa: E731
    assert f0(coat_ior(spec.specular)) == pytest.approx(f0(PLASTIC_IOR) * 0.5, rel=1e-6)
    from clearstereo.render.backends.mitsuba_bsdfs import BSDFS, Inputs

    assert BSDFS["plastic"](Inputs(None), Material(kind="plastic", roughness=0.0, specular=0.5))["int_ior"] == coat_ior(0.5)


def _build_leaf_blend(path, png, mapped=False):
    """A .blend: a plane whose Principled Alpha is an image's alpha (Closest; optionally read through a Mapping
    node of the UV map: turned 90 degrees, scaled 2 along u, moved by 0.25), before a wall; a box in a
    collection the view layer holds out, and one in an Indirect Only collection."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene

    def plane(name, sx, sy, z, uv, material):
        me = bpy.data.meshes.new(name)
        me.from_pydata([(-sx, -sy, z), (sx, -sy, z), (sx, sy, z), (-sx, sy, z)], [], [(0, 1, 2, 3)])
        me.uv_layers.new(name="UVMap").data.foreach_set("uv", np.asarray(uv, np.float32).ravel())
        me.materials.append(material)
        ob = bpy.data.objects.new(name, me)
        sc.collection.objects.link(ob)
        return ob

    leaf = bpy.data.materials.new("leaf")
    nt = leaf.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.9
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = bpy.data.images.load(str(png)), "Closest"
    nt.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
    if mapped:
        mapping, coords = nt.nodes.new("ShaderNodeMapping"), nt.nodes.new("ShaderNodeTexCoord")
        mapping.inputs["Location"].default_value = (0.25, 0.0, 0.0)
        mapping.inputs["Rotation"].default_value = (0.0, 0.0, np.pi / 2)
        mapping.inputs["Scale"].default_value = (2.0, 1.0, 1.0)
        nt.links.new(coords.outputs["UV"], mapping.inputs["Vector"])
        nt.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    wall = bpy.data.materials.new("wall")
    wall.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = 0.9
    sx, sy = FRONT[0] / 2, FRONT[1] / 2
    # our test rig looks along +z with +y down: the leaf's UVs put the image's top row at the top of the view
    plane("leaf", sx, sy, 1.0, [(0, 1), (1, 1), (1, 0), (0, 0)], leaf)
    plane("wall", BACK[0] / 2, BACK[1] / 2, 2.0, [(0, 0), (1, 0), (1, 1), (0, 1)], wall)
    for name in ("held", "indirect"):
        col = bpy.data.collections.new(name)
        sc.collection.children.link(col)
        me = bpy.data.meshes.new(f"{name}_box")
        me.from_pydata([(5, 0, 1), (6, 0, 1), (5, 1, 1)], [], [(0, 1, 2)])
        me.materials.append(wall)
        col.objects.link(bpy.data.objects.new(f"{name}_box", me))
    sc.world = bpy.data.worlds.new("sky")  # a white sky lights the wall
    next(n for n in sc.world.node_tree.nodes if n.bl_idname == "ShaderNodeBackground").inputs["Color"].default_value = (1, 1, 1, 1)
    layer = bpy.context.view_layer.layer_collection.children
    layer["held"].holdout, layer["indirect"].indirect_only = True, True
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.mark.parametrize("mapped", [False, True])
def test_a_blend_worlds_alpha_image_and_view_layer_flags(tmp_path, mapped):
    """A .blend world's alpha-image cut-out (on the UV map, or through a Mapping node) is passed through by the
    labels texel by texel and drawn so by Cycles; the view layer's holdout and Indirect Only collections are
    read as Cycles reads them."""
    pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")
    from clearstereo.render.backends import make_backend
    from clearstereo.scenes.description.scene import trs
    from clearstereo.scenes.worlds.blendfile import read_blend

    path = _build_leaf_blend(tmp_path / "leaf.blend", _alpha_png(tmp_path / "leaf.png"), mapped)
    world = read_blend(path)
    assert world.holdout == ["held_box"] and world.camera_invisible == ["indirect_box"]
    rng = np.random.default_rng(0)
    mats, objects, records = {}, [], {}
    for name in ("leaf", "wall"):
        mats[name], records[name], _ = blend_material(name, world.materials[name], {}, {}, rng)
        params = {"path": str(path), "material": name}
        if "uv_transform" in records[name]:  # as the blend preset passes it on (scenes.worlds.blendroom)
            params["uv_transform"] = records[name]["uv_transform"]
        objects.append((Shape("blend", params), name, trs()))
    leaf = records["leaf"]
    assert mats["leaf"].alpha_map.filter == "nearest" and leaf["translation"] == "as Cycles"
    mapping = [[0.0, -1.0, 0.25], [2.0, 0.0, 0.0]] if mapped else None  # location + turn (scale x uv)
    assert np.allclose(leaf.get("uv_transform", np.eye(3)[:2]), mapping if mapped else np.eye(3)[:2], atol=1e-6)  # Blender stores float32
    scene = make_scene(objects, materials=mats, r=rig(width=64, height=48, f=50.0, baseline=0.12))
    for o in scene.objects:
        o.family = "world"
    gt = compute_ground_truth(scene)
    _, d = scene.rig.pixel_rays("left")
    solid = _front_solid(d[:, 0], d[:, 1], mapping).reshape(48, 64)
    assert np.array_equal(gt.instance_left, np.where(solid, 1, 2))
    assert np.abs(gt.disp_left - 50.0 * 0.12 / np.where(solid, 1.0, 2.0)).max() <= 1e-4
    img = make_backend("blender", spp=8).render(scene, scene.world_meshes(), seed=0)["left"].mean(-1)
    lab = gt.instance_left.astype(int)
    inner = np.zeros_like(solid)
    inner[1:-1, 1:-1] = np.all([lab[1 + i : 47 + i, 1 + j : 63 + j] == lab[1:-1, 1:-1] for i in (-1, 0, 1) for j in (-1, 0, 1)], 0)
    assert img[inner & (lab == 1)].max() < 0.1  # the black leaf where the labels see it (its coat reflects the sky)
    assert img[inner & (lab == 2)].mean() > 5 * max(img[inner & (lab == 1)].mean(), 1e-3)  # the lit wall through its holes


def test_gltf_texture_transform_moves_the_uvs(tmp_path):
    """KHR_texture_transform (offset, rotation, scale, in glTF's UV frame, as the spec's matrix) is applied to the
    material's UVs before v is turned: the renderers and the labels read the texture where the file puts it."""
    import json

    from glb import write_glb

    from clearstereo.gltf import read_gltf
    from clearstereo.materials.pbr import gltf_material
    from clearstereo.scenes.worlds.assets import material_groups

    g = read_gltf(write_glb(tmp_path / "a.glb"))
    plain = material_groups(tmp_path / "a.glb")[0].uvs
    r = 0.3
    g.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
        "KHR_texture_transform": {"offset": [0.25, -0.5], "rotation": r, "scale": [2.0, 3.0]}
    }
    g.doc["materials"][2]["normalTexture"]["extensions"] = {"KHR_texture_transform": {"scale": [4.0, 4.0]}}
    (tmp_path / "b.gltf").write_text(json.dumps({**g.doc, "buffers": [{"byteLength": len(g.buffers[0]), "uri": "b.bin"}]}))
    (tmp_path / "b.bin").write_bytes(g.buffers[0])
    moved = material_groups(tmp_path / "b.gltf")
    u, v = plain[:, 0], 1.0 - plain[:, 1]  # back to glTF's frame
    su, sv = 2.0 * u, 3.0 * v
    want_u = np.cos(r) * su - np.sin(r) * sv + 0.25
    want_v = np.sin(r) * su + np.cos(r) * sv - 0.5
    assert np.allclose(moved[0].uvs, np.stack([want_u, 1.0 - want_v], 1), atol=1e-9)
    assert np.allclose(moved[2].uvs[:, 0], 4.0 * material_groups(tmp_path / "a.glb")[2].uvs[:, 0], atol=1e-9)
    assert gltf_material(read_gltf(tmp_path / "b.gltf"), 0)[1] == []  # nothing left out


def test_mappings_mitsuba_cannot_draw_alike_are_refused(tmp_path):
    png = _alpha_png(tmp_path / "leaf.png")
    image = {"name": "leaf", "path": png, "packed": False, "colorspace": "sRGB", "source": "FILE", "mean": [0.3, 0.3, 0.3, 0.5]}

    def tex(vector):
        return {
            "type": "ShaderNodeTexImage", "mute": False, "inputs": {"Vector": {"name": "Vector", "link": vector}},
            "image": image, "interpolation": "Closest", "extension": "REPEAT",
        }  # fmt: skip

    def mapping(rotation=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0)):
        ins = {"Vector": {"name": "Vector", "link": ["UV", "UV"]}, "Location": {"name": "Location", "value": [0.0, 0.0, 0.0]}}
        ins |= {"Rotation": {"name": "Rotation", "value": list(rotation)}, "Scale": {"name": "Scale", "value": list(scale)}}
        return {"type": "ShaderNodeMapping", "mute": False, "inputs": ins, "vector_type": "POINT"}

    uv = {"type": "ShaderNodeTexCoord", "mute": False, "inputs": {}}
    rng = np.random.default_rng(0)
    bsdf = _principled(**{"Base Color": {"link": ["T1", "Color"]}, "Alpha": {"link": ["T2", "Alpha"]}})
    same = _tree(bsdf, T1=tex(["M1", "Vector"]), T2=tex(["M1", "Vector"]), M1=mapping(scale=(3, 3, 1)), UV=uv)
    _, rec, _ = blend_material("tiles", same, {}, {}, rng)
    assert rec["translation"] == "as Cycles" and np.allclose(rec["uv_transform"], [[3, 0, 0], [0, 3, 0]])
    differ = _tree(bsdf, T1=tex(["M1", "Vector"]), T2=tex(["M2", "Vector"]), M1=mapping(scale=(3, 3, 1)), M2=mapping(), UV=uv)
    _, rec, _ = blend_material("tiles", differ, {}, {}, rng)
    assert "different Mappings" in rec["translation"] and "uv_transform" not in rec
    tilted = _tree(bsdf, T1=tex(["M1", "Vector"]), T2=tex(["M1", "Vector"]), M1=mapping(rotation=(0.3, 0, 0)), UV=uv)
    _, rec, _ = blend_material("tiles", tilted, {}, {}, rng)
    assert "base colour image 'leaf' read through Mapping 'M1' turned about X or Y (0.3, 0 rad)" in rec["translation"]


def test_a_bad_alpha_cutoff_is_one_line(tmp_path):
    import json

    from conftest import run_cli
    from glb import write_glb

    from clearstereo.gltf import read_gltf

    g = read_gltf(write_glb(tmp_path / "a.glb"))
    g.doc["materials"][0] |= {"alphaMode": "MASK", "alphaCutoff": 2.0}
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "b.gltf").write_text(json.dumps({**g.doc, "buffers": [{"byteLength": len(g.buffers[0]), "uri": "b.bin"}]}))
    (tmp_path / "assets" / "b.bin").write_bytes(g.buffers[0])
    res = run_cli(
        "render", "--preset", "tiny", "--num-scenes", "1", "--out", tmp_path / "ds",
        "--set", f"scene.objects.asset_dir={tmp_path / 'assets'}", "--set", "scene.objects.families={asset: 1}",
    )  # fmt: skip
    assert res.returncode == 2 and "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert "b.gltf: materials[0] (painted): alphaCutoff 2.0; expected 0..1" in res.stderr and not (tmp_path / "ds").exists()
