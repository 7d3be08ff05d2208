"""Scene description: JSON round trip, field-naming errors, meshes and samplers."""

import json

import numpy as np
import pytest
from conftest import make_scene

from clearstereo.groundtruth.raycast import RayCaster
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.description.scene import Shape, load_scene, scene_from_dict, trs
from clearstereo.scenes.geometry import mesh as M
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.scenes.samplers.objects import TABLE_GAP, glassware_rand
from clearstereo.schema import SchemaError, from_dict


def test_json_round_trip_is_exact(tmp_path):
    scene = scene_rand(sample_seed(3, 5), from_dict(SceneConfig, preset("tabletop")))
    path = tmp_path / "scene.json"
    path.write_text(scene.to_json())
    again = load_scene(path)
    assert again.to_json() == scene.to_json()
    for a, b in zip(scene.world_meshes(), again.world_meshes()):
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["rig"].pop("fx"), "scene.rig.fx: missing required field"),
        (lambda d: d["rig"].__setitem__("width", "wide"), "scene.rig.width: expected an integer"),
        (lambda d: d["objects"][1].__setitem__("material", "nope"), "scene.objects[1].material: 'nope' is not in scene.materials"),
        (lambda d: d["objects"][0].__setitem__("colour", 1), "scene.objects[0]: unknown field 'colour'"),
        (lambda d: d.__setitem__("schema_version", 99), "scene.schema_version: expected 1"),
        (lambda d: next(iter(d["materials"].values())).__setitem__("kind", "velvet"), "expected one of"),
    ],
)
def test_bad_fields_are_named(edit, message):
    scene = scene_rand(sample_seed(0, 0), from_dict(SceneConfig, preset("tiny")))
    data = json.loads(scene.to_json())
    edit(data)
    with pytest.raises(SchemaError, match=message.replace("[", r"\[").replace("]", r"\]")):
        scene_from_dict(data)


def test_bad_shape_parameter_is_named():
    scene = make_scene([(Shape("sphere", {"radius": 1.0, "rings": 8, "segmnts": 8}), "matte", trs((0, 0, 5)))])
    with pytest.raises(SchemaError, match=r"objects\[0\]\.shape\.params\.segmnts"):
        scene.world_meshes()


@pytest.mark.parametrize(
    "mesh, volume",
    [
        (M.sphere(1.0, 64, 128), 4 / 3 * np.pi),
        (M.box((1.0, 2.0, 3.0)), 6.0),
        (M.cylinder(0.5, 1.0, 128), np.pi * 0.25),
        (M.torus(0.5, 0.15, 64, 128), 2 * np.pi**2 * 0.5 * 0.15**2),
    ],
)
def test_closed_meshes_are_outward_and_near_analytic_volume(mesh, volume):
    assert mesh.signed_volume() == pytest.approx(volume, rel=5e-3)
    t = mesh.triangles
    fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    if mesh.normals is not None:  # shading normals agree with the winding
        assert (np.einsum("ij,ij->i", fn, mesh.normals[mesh.faces].mean(1)) > 0).mean() > 0.99


@pytest.mark.parametrize("kind", ["cup", "wine_glass", "bottle", "bowl", "vase"])
def test_glassware_has_walls(kind):
    """A ray through a vessel's body crosses outer and inner surfaces: 4 hits, and the shell is closed."""
    _, shape = glassware_rand(np.random.default_rng(1), kind)
    mesh = build_mesh(shape.kind, shape.params)
    assert mesh.signed_volume() > 0
    z = mesh.vertices[:, 2]
    h = z.max() - z.min()
    caster = RayCaster([mesh])
    height = z.min() + (0.92 if kind == "wine_glass" else 0.6) * h
    o = np.array([[-1.0, 0.0, height]])
    hits, t0 = 0, 0.0
    while True:
        t, prim = caster.intersect(o + (t0 + 1e-6) * np.array([[1.0, 0, 0]]), np.array([[1.0, 0, 0]]))
        if prim[0] < 0:
            break
        t0 += 1e-6 + t[0]
        hits += 1
    assert hits == 4


@pytest.mark.parametrize("name", ["tiny", "tabletop", "flying"])
def test_presets_sample_valid_scenes_with_glass(name):
    cfg = from_dict(SceneConfig, preset(name))
    kinds = set()
    for i in range(6):
        scene = scene_rand(sample_seed(0, i), cfg)
        assert scene.rig.width == cfg.width
        kinds |= {m.kind for m in scene.materials.values()}
        meshes = scene.world_meshes()
        assert all(len(m.faces) > 0 for m in meshes)
    assert "dielectric" in kinds


def test_objects_do_not_interpenetrate():
    cfg = from_dict(SceneConfig, {**preset("tabletop"), "objects": {"count": [8, 8]}})
    scene = scene_rand(sample_seed(1, 2), cfg)
    boxes = []
    for obj, mesh in zip(scene.objects, scene.world_meshes()):
        if obj.family in ("glassware", "primitive", "pane", "mirror"):
            boxes.append((mesh.vertices[:, :2].min(0), mesh.vertices[:, :2].max(0), mesh.vertices[:, 2].min()))
    assert len(boxes) >= 4
    for _, _, zmin in boxes:
        assert zmin == pytest.approx(TABLE_GAP, abs=1e-6)  # resting just above the table, never coplanar with it
    centres = [((lo + hi) / 2, np.linalg.norm(hi - lo) / 2) for lo, hi, _ in boxes]
    for i in range(len(centres)):
        for j in range(i):
            # Disjoint circumscribed circles of the footprints: the objects cannot overlap.
            assert np.linalg.norm(centres[i][0] - centres[j][0]) > centres[i][1] + centres[j][1]


def test_material_yaml_adds_a_class(tmp_path):
    from clearstereo.materials.library import load_library, material_rand
    from clearstereo.materials.spec import material_class

    f = tmp_path / "mine.yaml"
    f.write_text(
        "milky_liquid:\n  kind: dielectric\n  ior: [1.33, 1.36]\n  roughness: [0.2, 0.4]\n  tint: [0.9, 0.85, 0.8]\n"
        "painted_mirror:\n  kind: conductor\n  color: [0.9, 0.9, 0.9]\n  booster_class: 1\n"
    )
    lib = load_library([str(f)])
    m = material_rand(np.random.default_rng(0), lib["milky_liquid"])
    assert m.kind == "dielectric" and 1.33 <= m.ior <= 1.36 and material_class(m) == 3
    assert material_class(material_rand(np.random.default_rng(0), lib["painted_mirror"])) == 1
    f.write_text("broken:\n  kind: dielectric\n  ior: 7\n")
    with pytest.raises(SchemaError, match="mine.yaml: broken"):
        load_library([str(f)])


def test_textures_are_deterministic_and_image_textures_are_linearised(tmp_path):
    from PIL import Image

    from clearstereo.materials.spec import Texture
    from clearstereo.materials.textures import texture_image

    for kind in ("checker", "stripes", "noise"):
        a = texture_image(Texture(kind=kind, scale=8, seed=3, resolution=64))
        assert a.shape == (64, 64, 3) and a.dtype == np.float32
        assert np.array_equal(a, texture_image(Texture(kind=kind, scale=8, seed=3, resolution=64)))
        assert a.std() > 0.05  # has contrast to match on
    c = texture_image(Texture(kind="checker", scale=4, resolution=64, colors=((0, 0, 0), (1, 1, 1))))
    assert c[0, 0, 0] != c[0, 16, 0] and c[0, 0, 0] == c[0, 32, 0]  # 4 cells across, alternating
    Image.fromarray(np.full((8, 8, 3), 128, np.uint8)).save(tmp_path / "grey.png")
    img = texture_image(Texture(kind="image", path=str(tmp_path / "grey.png"), resolution=16))
    assert np.allclose(img, ((128 / 255 + 0.055) / 1.055) ** 2.4, atol=1e-4)  # sRGB 128 -> linear 0.216


def _scene_bytes(preset_name: str, families: dict | None, index: int) -> str:
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    data = preset(preset_name)
    if families is not None:
        data.setdefault("objects", {}).update(families=families, count=[2, 3])
    return scene_rand(sample_seed(11, index), from_dict(SceneConfig, data, "scene")).to_json()


@pytest.mark.parametrize("preset_name", ["tiny", "tabletop", "flying", "room"])
def test_each_preset_is_built_twice_to_the_same_bytes(preset_name):
    """Built twice in one process (shared caches, module state) the scene files are identical, and each index differs."""
    first = [_scene_bytes(preset_name, None, i) for i in range(3)]
    assert first == [_scene_bytes(preset_name, None, i) for i in range(3)]
    assert len(set(first)) == 3


@pytest.mark.parametrize("family", ["glassware", "primitive", "pane", "mirror", "mesh", "shaped_glass", "solid_glass", "clear_plastic"])
def test_each_object_family_is_built_twice_to_the_same_bytes(family, tmp_path):
    import trimesh

    from clearstereo.scenes.description.scene import scene_from_dict

    families = {family: 1.0}
    if family == "mesh":
        trimesh.creation.icosphere(subdivisions=1).export(tmp_path / "ball.obj")
        trimesh.creation.box().export(tmp_path / "box.ply")
        import clearstereo.scenes.description.config as config
        from clearstereo.scenes.description.presets import preset

        data = preset("tabletop")
        data.setdefault("objects", {}).update(families=families, count=[2, 3], mesh_dir=str(tmp_path))
        from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
        from clearstereo.schema import from_dict

        build = lambda: scene_rand(sample_seed(3, 0), from_dict(config.SceneConfig, data, "scene")).to_json()  # noqa: E731
        a, b = build(), build()
    else:
        a, b = _scene_bytes("tabletop", families, 0), _scene_bytes("tabletop", families, 0)
    assert a == b
    scene = scene_from_dict(json.loads(a))
    assert any(o.family == family for o in scene.objects), [o.family for o in scene.objects]
    meshes_a, meshes_b = scene.world_meshes(), scene_from_dict(json.loads(b)).world_meshes()
    assert all(np.array_equal(x.vertices, y.vertices) and np.array_equal(x.faces, y.faces) for x, y in zip(meshes_a, meshes_b))


@pytest.mark.parametrize("preset_name", ["tiny", "room"])
def test_a_seed_is_read_not_advanced(preset_name):
    """The same SeedSequence object, given twice, gives the same scene (spawn() on it would give other children
    the second time); and the named streams are the children a fresh sequence's spawn() hands out, so scenes
    made before the streams had names stay the same."""
    from clearstereo import seeds

    cfg = from_dict(SceneConfig, {**preset(preset_name), "width": 64, "height": 48})
    seed = sample_seed(3, 1)
    assert scene_rand(seed, cfg).to_json() == scene_rand(seed, cfg).to_json()
    assert seed.n_children_spawned == 0
    fresh = sample_seed(3, 1).spawn(6)
    for k in (seeds.CAMERA, seeds.OBJECTS, seeds.MATERIALS, seeds.LIGHTS, seeds.SENSOR, seeds.ILLUMINATION):
        assert (seeds.stream(seed, k).generate_state(4) == fresh[k].generate_state(4)).all()
    assert seeds.uint32(seed, 1, 2) == seeds.uint32(sample_seed(3, 1), 1, 2) != seeds.uint32(seed, 0, 2)
