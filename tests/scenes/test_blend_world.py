"""A user's .blend as the world (issue 19): the triangles Cycles renders, classes from node trees, our objects
on its supports, both backends, exact labels, files carried with the dataset, one-line errors."""

import json
import shutil

import numpy as np
import pytest
from brute_force import assert_first_surface_matches_brute_force
from conftest import moved_and_repaired, run_cli

pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")

from clearstereo.materials.blendmat import Unclassified, blend_material  # noqa: E402
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset  # noqa: E402
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand  # noqa: E402
from clearstereo.scenes.worlds.blendfile import BlendError, read_blend  # noqa: E402
from clearstereo.schema import SchemaError, from_dict  # noqa: E402

CYLINDER_TRIS = 4 * 32 - 4  # Blender's default 32-sided cylinder: 32 side quads, two 32-gon caps
SPHERE_TRIS = 2 * 32 * 15  # primitive_uv_sphere_add: 32 segments, 16 rings


def build_room(path, *, mixture=False, toon=False, invisible=False, scale_length=1.0, soft_light=False, walls=None):
    """A room with a table, a glass row (array modifier), an instanced collection (a metal ball), a Principled
    glass, an image-textured floor, a subdivided bowl (render levels differ from the viewport's), a text, a
    hidden box; optionally a metallic-0.5 mixture, a Toon shader, an object only the camera cannot see, and
    walls and a ceiling (a box) facing "inward" or "outward" (Blender's cube as it is added)."""
    import bpy
    from PIL import Image

    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.unit_settings.scale_length = scale_length
    s = 1.0 / scale_length  # Blender units per metre

    def principled(name, **inputs):
        m = bpy.data.materials.new(name)
        b = next(n for n in m.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
        for k, v in inputs.items():
            b.inputs[k].default_value = v
        return m

    png = path.parent / "floor.png"
    checker = (np.indices((32, 32)).sum(0) // 4 % 2 * 180 + 40).astype(np.uint8)
    Image.fromarray(np.stack([checker] * 3, -1)).save(png)
    floor = principled("floor", Roughness=0.9)
    tex = floor.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.load(str(png))
    floor.node_tree.links.new(tex.outputs["Color"], floor.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
    glass = principled("glass", **{"Transmission Weight": 1.0, "Roughness": 0.0, "IOR": 1.45})
    metal = principled("metal", Metallic=1.0, Roughness=0.2, **{"Base Color": (0.9, 0.8, 0.7, 1)})
    wood = principled("wood", Roughness=0.7, **{"Base Color": (0.5, 0.3, 0.1, 1)})

    def add(op, material, **kw):
        op(**{k: (tuple(c * s for c in v) if k == "location" else v) for k, v in kw.items()})
        ob = bpy.context.active_object
        if material is not None:
            ob.data.materials.append(material)
        return ob

    add(bpy.ops.mesh.primitive_plane_add, floor, size=4 * s)
    table = add(bpy.ops.mesh.primitive_cube_add, wood, size=s, location=(0, 0, 0.4))
    table.scale = (1.0, 0.6, 0.4)
    g = add(bpy.ops.mesh.primitive_cylinder_add, glass, radius=0.04 * s, depth=0.1 * s, location=(-0.35, 0.2, 0.6505))
    arr = g.modifiers.new("row", "ARRAY")
    arr.count, arr.relative_offset_displace = 3, (2.5, 0, 0)
    props = bpy.data.collections.new("props")
    ball = add(bpy.ops.mesh.primitive_uv_sphere_add, metal, radius=0.05 * s, location=(0, 0, 0.0505))
    for c in ball.users_collection:
        c.objects.unlink(ball)
    props.objects.link(ball)
    inst = bpy.data.objects.new("ball_instance", None)
    inst.instance_type, inst.instance_collection = "COLLECTION", props
    inst.location = (0.35 * s, 0.2 * s, 0.6 * s)
    sc.collection.objects.link(inst)
    bowl = add(bpy.ops.mesh.primitive_cube_add, wood, size=0.08 * s, location=(0.4, -0.2, 0.6405))
    sub = bowl.modifiers.new("smooth", "SUBSURF")
    sub.levels, sub.render_levels = 0, 1
    add(bpy.ops.object.text_add, wood, location=(1.2, 1.2, 0.0))
    hidden = add(bpy.ops.mesh.primitive_cube_add, metal, size=0.2 * s, location=(0, -0.1, 0.9))
    hidden.hide_render = True
    if walls:
        box = add(bpy.ops.mesh.primitive_cube_add, wood, size=s, location=(0, 0, 1.25))
        box.scale = (4.2, 4.2, 2.6)
        if walls == "inward":
            box.data.flip_normals()
    if mixture:
        add(bpy.ops.mesh.primitive_cube_add, principled("half_metal", Metallic=0.5), size=0.3 * s, location=(1.5, 1.5, 0.15))
    if toon:
        m = bpy.data.materials.new("toon")
        nt = m.node_tree
        nt.nodes.clear()
        out, toon_node = nt.nodes.new("ShaderNodeOutputMaterial"), nt.nodes.new("ShaderNodeBsdfToon")
        nt.links.new(toon_node.outputs[0], out.inputs["Surface"])
        add(bpy.ops.mesh.primitive_cube_add, m, size=0.3 * s, location=(-1.5, 1.5, 0.15))
    if invisible:
        ghost = add(bpy.ops.mesh.primitive_cube_add, wood, size=0.3 * s, location=(-1.5, -1.5, 0.15))
        ghost.name, ghost.visible_camera = "ghost", False
    lamp = bpy.data.lights.new("lamp", "POINT")
    lamp.energy, lamp.shadow_soft_size = 300.0, 0.2 if soft_light else 0.0
    lo = bpy.data.objects.new("lamp", lamp)
    lo.location = (0.5 * s, -0.8 * s, 2.0 * s)
    sc.collection.objects.link(lo)
    world = bpy.data.worlds.new("sky")
    next(n for n in world.node_tree.nodes if n.bl_idname == "ShaderNodeBackground").inputs["Color"].default_value = (0.5, 0.6, 0.8, 1)
    sc.world = world
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.data.lens = 30.0
    cam.location, cam.rotation_euler = (0.0, -1.0 * s, 1.1 * s), (np.radians(62), 0, 0)
    sc.collection.objects.link(cam)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return build_room(tmp_path_factory.mktemp("blend") / "room.blend")


def blend_cfg(path, w=64, h=48, **world):
    return from_dict(SceneConfig, {**preset("blend"), "width": w, "height": h, "world": {"blend": str(path), **world}})


def test_the_world_is_the_triangles_cycles_renders(room, tmp_path):
    w = read_blend(room)
    counts = {k: len(m.faces) for k, m in w.groups.items()}
    assert counts["glass"] == 3 * CYLINDER_TRIS  # the array modifier's three copies
    assert counts["metal"] == SPHERE_TRIS  # the collection instance; the hidden box (also metal) is left out
    assert counts["floor"] == 2
    # table (12) + the bowl at its render level (6 faces x 4 quads x 2) + the text, as meshes
    assert counts["wood"] > 12 + 48
    glass_z = w.groups["glass"].vertices[:, 2]
    assert glass_z.min() == pytest.approx(0.6005, abs=1e-6) and glass_z.max() == pytest.approx(0.7005, abs=1e-6)
    xs = w.groups["metal"].vertices[:, 0]
    assert (xs.min() + xs.max()) / 2 == pytest.approx(0.35, abs=1e-6)  # placed by the instancing empty
    assert w.lights[0]["type"] == "POINT" and w.lights[0]["position"] == pytest.approx([0.5, -0.8, 2.0])
    assert "Cam" in w.cameras and len(w.sha256) == 16 and w.unit_scale == 1.0
    # another unit: the file's units times scale_length are metres
    cm = read_blend(build_room(tmp_path / "cm.blend", scale_length=0.01))
    assert cm.unit_scale == pytest.approx(0.01)
    assert np.allclose(np.sort(cm.groups["glass"].vertices[:, 2]), np.sort(glass_z), atol=1e-5)


def test_cycles_depth_is_the_ground_truth(room):
    """Cycles renders the file itself (and our objects): its depth at pixel centres is our ground truth."""
    from clearstereo.dataset.check import _interior
    from clearstereo.groundtruth import compute_ground_truth
    from clearstereo.render.backends import make_backend

    scene = scene_rand(sample_seed(3, 0), blend_cfg(room, 96, 64))
    gt = compute_ground_truth(scene)
    z = make_backend("blender", spp=1).depth_pass(scene, scene.world_meshes(), "left")
    inner = _interior(gt.depth_left > 0, gt.depth_left, max_step=0.02)
    assert inner.sum() > 2000
    assert (np.abs(z - gt.depth_left)[inner] / gt.depth_left[inner]).max() <= 1e-4
    assert_first_surface_matches_brute_force(scene)


def test_classes_from_node_trees_and_our_objects_on_the_table(room):
    cfg = blend_cfg(room)
    scene = scene_rand(sample_seed(1, 0), cfg)
    assert scene.to_json() == scene_rand(sample_seed(1, 0), cfg).to_json()
    info = scene.info["world"]
    mats = info["materials"]
    assert (mats["glass"]["class"], mats["glass"]["kind"], mats["glass"]["ior"]) == (3, "dielectric", 1.45)
    assert (mats["metal"]["class"], mats["floor"]["class"], mats["wood"]["class"]) == (2, 0, 0)
    assert all(m["translation"] == "as Cycles" for m in mats.values()) and info["untranslated"] == []
    assert scene.materials[mats["floor"]["key"]].texture.kind == "image"
    assert [s["top"] for s in info["supports"]] == [pytest.approx(0.6)]  # the table top; the floor is too low
    ours = [(o, m) for o, m in zip(scene.objects, scene.world_meshes()) if o.family not in ("world", "world_light")]
    assert info["objects_placed"] >= 3 and ours
    world_tri = np.concatenate([m.triangles for o, m in zip(scene.objects, scene.world_meshes()) if o.family == "world"])
    for obj, mesh in ours:  # on the table, clear of the room's triangles (the glasses, the ball, the bowl)
        lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
        assert lo[2] >= 0.6 + 4e-4
        near = (world_tri.max(1) >= lo - 1e-4).all(1) & (world_tri.min(1) <= hi + 1e-4).all(1) & (world_tri[:, :, 2].max(1) > 0.6001)
        assert not near.any(), obj.name
    eye = np.asarray(scene.rig.pose)[:3, 3]
    assert np.abs(eye[:2]).max() < 2.0 and 0.6 < eye[2] < 1.3


def test_every_label_through_the_worlds_glass_matches_a_brute_force_walk(room):
    """Every layer, the behind label and which object each is, against a float64 walk over every triangle."""
    from reference_walk import brute_force_layers, compare_layers

    from clearstereo.groundtruth import compute_ground_truth

    scene = scene_rand(sample_seed(4, 0), blend_cfg(room, 48, 32))
    meshes = scene.world_meshes()
    gt = compute_ground_truth(scene, meshes)
    transparent = [scene.materials[o.material].transparent for o in scene.objects]
    compare_layers(gt, brute_force_layers(scene, meshes), scene.rig, transparent=transparent)  # the room is open: rays leave it
    assert (gt.class_left == 3).sum() > 20 and (gt.layers_disp[1] > 0).sum() > 20


def test_the_files_cameras_as_left_views(room):
    scene = scene_rand(sample_seed(0, 0), blend_cfg(room, 120, 80, cameras=["Cam"]))
    r = scene.rig
    assert r.fx == pytest.approx(30.0 / 36.0 * 120) and (r.cx, r.cy) == (60.0, 40.0)
    pose = np.asarray(r.pose)
    assert pose[:3, 3] == pytest.approx([0.0, -1.0, 1.1])
    forward = pose[:3, 2]  # OpenCV +z: Blender's -z rotated 62 degrees about x
    assert forward == pytest.approx([0.0, np.sin(np.radians(62)), -np.cos(np.radians(62))], abs=1e-6)  # Blender keeps float32
    assert scene.info["world"]["camera"] == "Cam"
    with pytest.raises(SchemaError, match="has no camera 'Nope'"):
        scene_rand(sample_seed(0, 0), blend_cfg(room, cameras=["Nope"]))


def _tree(nodes, output_link):
    return {
        "output": "out",
        "nodes": {
            "out": {"type": "ShaderNodeOutputMaterial", "mute": False, "inputs": {"Surface": {"name": "Surface", "link": output_link}}},
            **nodes,
        },
    }


def _node(kind, **inputs):
    return {
        "type": kind,
        "mute": False,
        "inputs": {
            k: ({"name": k, "link": v[1:]} if isinstance(v, tuple) and v[0] == "link" else {"name": k, "value": v})
            for k, v in inputs.items()
        },
    }


def test_node_trees_by_their_dominant_branch():
    rng = np.random.default_rng(0)
    # glass and a glossy coat mixed by Fresnel: a dielectric for the labels, a refusal for Mitsuba
    tree = _tree(
        {
            "mix": _node(
                "ShaderNodeMixShader", Fac=("link", "fres", "Fac"), Shader=("link", "g", "BSDF"), Shader_001=("link", "gl", "BSDF")
            ),
            "fres": _node("ShaderNodeFresnel", IOR=1.5),
            "g": _node("ShaderNodeBsdfGlass", Color=[1, 1, 1, 1], Roughness=0.0, IOR=1.33),
            "gl": _node("ShaderNodeBsdfAnisotropic", Color=[1, 1, 1, 1], Roughness=0.0),
        },
        ["mix", "Shader"],
    )
    m, rec, refused = blend_material("water", tree, {}, {}, rng)
    assert (m.kind, rec["class"], m.ior) == ("dielectric", 3, 1.33) and rec["translation"] == "not as Cycles: " + "; ".join(refused)
    assert refused[0].startswith("Mix Shader")
    # an emission added to a diffuse surface: the surface
    tree = _tree(
        {
            "add": _node("ShaderNodeAddShader", Shader=("link", "e", "Emission"), Shader_001=("link", "d", "BSDF")),
            "e": _node("ShaderNodeEmission", Color=[1, 1, 1, 1], Strength=2.0),
            "d": _node("ShaderNodeBsdfDiffuse", Color=[0.2, 0.3, 0.4, 1], Roughness=0.0),
        },
        ["add", "Shader"],
    )
    m, rec, _ = blend_material("lamp_shade", tree, {}, {}, rng)
    assert (m.kind, rec["class"]) == ("diffuse", 0) and "Add Shader" in rec["translation"]
    # a constant mix factor picks its branch exactly
    tree = _tree(
        {
            "mix": _node("ShaderNodeMixShader", Fac=1.0, Shader=("link", "d", "BSDF"), Shader_001=("link", "gl", "BSDF")),
            "d": _node("ShaderNodeBsdfDiffuse", Color=[0.2, 0.3, 0.4, 1], Roughness=0.0),
            "gl": _node("ShaderNodeBsdfAnisotropic", Color=[0.9, 0.9, 0.9, 1], Roughness=0.1, Anisotropy=0.0),
        },
        ["mix", "Shader"],
    )
    m, rec, _ = blend_material("chrome", tree, {}, {}, rng)
    assert (m.kind, rec["class"], rec["translation"]) == ("conductor", 2, "as Cycles") and m.roughness == pytest.approx(0.01)
    # a shader we cannot tell: one line naming material and node, unless the override table names it
    tree = _tree({"t": _node("ShaderNodeBsdfToon", Color=[1, 1, 1, 1])}, ["t", "BSDF"])
    with pytest.raises(Unclassified, match=r"material 'cel': node 't' \(ShaderNodeBsdfToon\)"):
        blend_material("cel", tree, {}, {}, rng)
    m, rec, _ = blend_material("cel", tree, {"ce*": "conductor"}, {}, rng)
    assert (m.kind, rec["class"]) == ("conductor", 2) and rec["from"] == "override 'ce*' -> conductor"


def test_a_dataset_of_a_blend_world_in_both_backends(room, tmp_path):
    """Both backends render it alike with the same ground truth; files travel into DIR/assets/; meta.json
    lists every material's class; a moved dataset (original .blend and image deleted) repairs and grows."""
    from clearstereo import sample_format

    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(room, src / "room.blend")
    shutil.copy(room.parent / "floor.png", src / "floor.png")
    images = {}
    for backend in ("mitsuba", "blender"):
        out = tmp_path / backend
        args = ["render", "--preset", "blend", "--backend", backend, "--num-scenes", 2, "--seed", 5, "--width", 64, "--height", 48]
        res = run_cli(*args, "--spp", 32, "--set", f"scene.world.blend={src / 'room.blend'}", "--out", out, "--quiet")
        assert res.returncode == 0, res.stderr
        images[backend] = [sample_format.read(f, "left").astype(np.float64) for f in sample_format.sample_folders(out)]
    for a, b in zip(*(sample_format.sample_folders(tmp_path / k) for k in ("mitsuba", "blender"))):
        for name in sample_format.GT_FILES:
            assert (a / name).read_bytes() == (b / name).read_bytes(), name
    for m, b in zip(images["mitsuba"], images["blender"]):  # denoised 32 spp each: the mean level within 6 %
        assert abs(m.mean() - b.mean()) <= 0.06 * b.mean(), (m.mean(), b.mean())
    out = tmp_path / "mitsuba"
    folder = out / "scenes" / "000000"
    scene = json.loads((folder / "scene.json").read_text())
    paths = {o["shape"]["params"]["path"] for o in scene["objects"] if o["shape"]["kind"] == "blend"}
    assert len(paths) == 1 and next(iter(paths)).startswith("../../assets/") and next(iter(paths)).endswith("-room.blend")
    meta = json.loads((folder / "meta.json").read_text())
    world = {v["blend_material"]: v for v in meta["materials"].values() if "blend_material" in v}
    assert (world["glass"]["class"], world["metal"]["class"], world["floor"]["class"]) == (3, 2, 0)
    assert world["glass"]["from"].startswith("node tree: ShaderNodeBsdfPrincipled")
    assert scene["info"]["world"]["materials"]["glass"]["class"] == 3
    cls = sample_format.read(folder, "class_left")
    assert (cls == 3).sum() > 20
    assert run_cli("check", out).returncode == 0
    moved = moved_and_repaired(out, tmp_path, src)
    res = run_cli("render", "--preset", "blend", "--num-scenes", 3, "--seed", 5, "--width", 64, "--height", 48, "--spp", 32,
                  "--set", f"scene.world.blend={src / 'room.blend'}", "--out", moved, "--quiet")  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert (moved / "scenes" / "000002" / "left.png").is_file()


def test_a_failed_first_sample_leaves_the_folder_and_the_dataset_keeps_its_world(tmp_path):
    """Walls facing out of the room: no clear spot, the message says why and the folder is left as it was; the
    fixed file renders (its copy is the fixed one); the file edited in place is refused when growing, and a
    sample made from another version is flagged by check."""
    src = tmp_path / "src"
    src.mkdir()
    build_room(src / "room.blend", walls="outward")
    args = ["render", "--preset", "blend", "--num-scenes", 2, "--width", 32, "--height", 24, "--spp", 1, "--quiet"]
    args += ["--set", f"scene.world.blend={src / 'room.blend'}", "--out"]
    (tmp_path / "empty").mkdir()
    for out in (tmp_path / "ds", tmp_path / "empty"):
        res = run_cli(*args, out)
        assert res.returncode == 2 and "Traceback" not in res.stderr and res.stderr.count("error:") == 1, res.stderr
        assert "no clear spot for the stereo rig" in res.stderr and "must face into the room" in res.stderr
    assert not (tmp_path / "ds").exists() and list((tmp_path / "empty").iterdir()) == []
    build_room(src / "room.blend", walls="inward")
    res = run_cli(*args, tmp_path / "ds")
    assert res.returncode == 0, res.stderr
    manifest = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    rec = manifest["user_files"]["world.blend"]
    from clearstereo.fileio import file_sha256

    copy = tmp_path / "ds" / "assets" / "folders" / "world.blend" / "room.blend"
    assert rec["sha256"] == file_sha256(src / "room.blend") and rec["copy_sha256"] == file_sha256(copy)
    scene = json.loads((tmp_path / "ds" / "scenes" / "000000" / "scene.json").read_text())
    assert scene["info"]["world"]["sha256"] == rec["sha256"]
    build_room(src / "room.blend")  # edited in place: the walls taken out
    res = run_cli(*[a if a != 2 else 3 for a in args], tmp_path / "ds")
    assert res.returncode == 2 and "room.blend has changed since the dataset" in res.stderr and "--overwrite" in res.stderr, res.stderr
    assert not (tmp_path / "ds" / "scenes" / "000002").exists()
    scene["info"]["world"]["sha256"] = "0123456789abcdef"  # what growing it before this check made: a sample of another world
    (tmp_path / "ds" / "scenes" / "000000" / "scene.json").write_text(json.dumps(scene))
    res = run_cli("check", tmp_path / "ds")
    assert res.returncode == 1 and "BAD 000000: scene.json: made from another version of room.blend" in res.stdout, res.stdout


@pytest.mark.parametrize(
    "kind, message, remedy",
    [
        ("mixture", "material 'half_metal': metallic 0.5 (a mixture)", "or name the material in scene.world.materials"),
        ("invisible", "object 'ghost': invisible to the camera only", "or make the object visible to camera rays"),
        ("soft_light", "light 'lamp': radius 0.2 m", "or give the light hard edges in Blender (point and spot radius 0"),
    ],
)
def test_mitsuba_refuses_what_it_would_not_draw_as_cycles(tmp_path, kind, message, remedy):
    """One line naming what is refused, with the remedy for that kind of thing (a light is not a material)."""
    path = build_room(tmp_path / "r.blend", **{kind: True})
    args = ["render", "--preset", "blend", "--num-scenes", 1, "--width", 48, "--height", 32, "--spp", 2, "--quiet"]
    res = run_cli(*args, "--set", f"scene.world.blend={path}", "--out", tmp_path / "ds")
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert message in res.stderr and "--backend blender" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert remedy in res.stderr and (kind == "mixture") == ("scene.world.materials" in res.stderr), res.stderr
    assert not (tmp_path / "ds").exists()


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p.write_text("not blender"), "not a .blend file"),
        (lambda p: None, "no such .blend file"),
        (lambda p: build_room(p, toon=True), "node 'Toon BSDF' (ShaderNodeBsdfToon)"),
    ],
)
def test_bad_worlds_are_one_line_and_write_nothing(tmp_path, make, message):
    path = tmp_path / "w.blend"
    make(path)
    if path.exists() and message.startswith("not"):
        with pytest.raises(BlendError, match=message):
            read_blend(path)
    res = run_cli("render", "--preset", "blend", "--num-scenes", 1, "--set", f"scene.world.blend={path}", "--out", tmp_path / "ds")
    assert res.returncode == 2 and "Traceback" not in res.stderr and message in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "ds").exists()


def test_the_demo_kitchen_holds_supports_rigs_and_a_users_asset(tmp_path):
    """The README's example: the kitchen's supports and rigs, with a glTF asset among our objects; one pair
    renders from the command line and passes check."""
    from glb import write_glb

    from clearstereo.scenes.worlds.kitchen import build_kitchen

    path = build_kitchen(tmp_path / "kitchen.blend")
    (tmp_path / "assets").mkdir()
    write_glb(tmp_path / "assets" / "stand.glb")
    with_asset = from_dict(
        SceneConfig,
        {**preset("blend"), "width": 160, "height": 90, "world": {"blend": str(path)},
         "objects": {**preset("blend")["objects"], "asset_dir": str(tmp_path / "assets"), "families": {"container": 1.0, "asset": 3.0}}},
    )  # fmt: skip
    assert any(o.family == "asset" for o in scene_rand(sample_seed(0, 0), with_asset).objects)
    res = run_cli("render", "--preset", "blend", "--num-scenes", 1, "--width", 64, "--height", 48, "--spp", 4,
                  "--set", f"scene.world.blend={path}", "--out", tmp_path / "ds", "--quiet")  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert run_cli("check", tmp_path / "ds").returncode == 0
    cfg = blend_cfg(path, 160, 90)
    tops = set()
    for i in range(4):
        scene = scene_rand(sample_seed(0, i), cfg)
        info = scene.info["world"]
        tops |= {s["top"] for s in info["supports"]}
        assert info["untranslated"] == [] and info["objects_placed"] >= 3
        classes = {m["class"] for m in info["materials"].values()}
        assert classes == {0, 1, 2, 3}
    assert {0.9, 0.76} <= tops  # the counter and the table
