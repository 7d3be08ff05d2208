"""glTF / GLB assets with their own materials: the file's triangles exactly (node tree, instances, Y-up), the
materials by their dominant branch (classes and transparency), base colour textures read from inside the
file, exact ground truth, a dataset that carries its assets, and bad files refused in one line."""

import json

import numpy as np
import pytest
from brute_force import assert_first_surface_matches_brute_force
from conftest import run_cli
from glb import BLUE, FACES, NODES, RED, box, write_glb

from clearstereo.colour import srgb_to_linear
from clearstereo.gltf import NO_MATERIAL, GltfError, read_gltf
from clearstereo.materials.pbr import gltf_material
from clearstereo.materials.spec import material_class
from clearstereo.materials.surface_maps import normal_image, roughness_image
from clearstereo.materials.textures import texture_image
from clearstereo.scenes.description.config import SceneConfig
from clearstereo.scenes.description.presets import preset
from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
from clearstereo.scenes.worlds.assets import Y_UP_TO_Z_UP, material_groups
from clearstereo.schema import from_dict


def _node(k):
    from clearstereo.gltf import _node_matrix

    return _node_matrix(NODES[k])


def _world(v, m):
    return (v @ m[:3, :3].T + m[:3, 3]) @ Y_UP_TO_Z_UP.T


def test_triangles_are_the_files_through_its_node_tree(tmp_path):
    groups = material_groups(write_glb(tmp_path / "a.glb"))
    assert sorted(groups) == [0, 1, 2]
    post = box((0.02, 0.05, 0.02)).astype(np.float64)
    a, b = _world(post, _node(0) @ _node(2)), _world(post, _node(0) @ _node(3))
    expect = np.concatenate([a, b])[np.concatenate([FACES, FACES + 8])]  # both instances of the steel post
    steel = groups[1]
    got = steel.vertices[steel.faces].reshape(-1, 9)
    order = lambda t: t[np.lexsort(np.round(t, 9).T[::-1])]  # noqa: E731 (instances come in the reader's order)
    assert np.allclose(order(got), order(expect.reshape(-1, 9)), atol=1e-12)
    # the node's rotation and non-uniform scale, and Y-up -> Z-up: the post stands 0.1 m tall along +z
    assert np.isclose(a[:, 2].max() - a[:, 2].min(), 0.1) and np.isclose(a[:, 2].min(), 0.04)
    # outward faces stay outward (a closed box's signed volume is positive)
    tri = groups[0].vertices[groups[0].faces]
    assert np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6 == pytest.approx(0.2 * 0.04 * 0.12)
    # v is flipped: glTF's v = 0 (top row of the image) is our v = 1
    assert np.allclose(groups[0].uvs[:, 1], 1 - (box((0.2, 0.04, 0.12))[:, 2] / 0.12 + 0.5))


def test_materials_by_their_dominant_branch(tmp_path):
    g = read_gltf(write_glb(tmp_path / "a.glb"))
    (painted, n0), (steel, _), (glass, n2) = (gltf_material(g, k) for k in range(3))
    assert (painted.kind, material_class(painted)) == ("diffuse", 0) and painted.texture.image == 0
    alpha = (0.3 * 128 / 255) ** 2  # roughnessFactor x G, squared
    assert (steel.kind, material_class(steel), steel.roughness) == ("conductor", 2, pytest.approx(alpha))
    assert (steel.roughness_map.kind, steel.roughness_map.image) == ("image", 1)
    assert np.allclose(roughness_image(steel.roughness, steel.roughness_map), alpha, atol=1e-6)
    assert (glass.kind, material_class(glass), glass.ior, glass.transparent) == ("dielectric", 3, 1.45, True)
    # attenuation over the 1 cm thickness, split over the wall's two interfaces
    assert np.allclose(glass.tint, np.array([0.8, 0.9, 1.0]) ** (0.01 / 0.1), atol=1e-6)
    assert n0 == [] and not any("normalTexture" in n for n in n2)
    # the normal map is the image inside the file, read linearly (0.5 + 0.5 n): the blue corner's normal
    assert (glass.bump_map.kind, glass.bump_map.image, glass.bump_map.strength) == ("image", 0, 1.0)
    n = np.array(BLUE) / 255 * 2 - 1
    assert np.allclose(normal_image(glass.bump_map)[0, 0], 0.5 + 0.5 * n / np.linalg.norm(n), atol=1e-6)
    default, notes = gltf_material(g, NO_MATERIAL)  # glTF's default material: metallic 1, roughness 1
    assert (default.kind, default.roughness) == ("conductor", 1.0) and "glTF's default" in notes[0] and "a rough metal" in notes[0]
    # the base colour image is read from inside the file, sRGB decoded; its top-left quarter is blue
    img = texture_image(painted.texture)
    assert img.shape == (8, 8, 3)
    assert np.allclose(img[0, 0], srgb_to_linear(np.array(BLUE) / 255), atol=1e-6)
    assert np.allclose(img[-1, -1], srgb_to_linear(np.array(RED) / 255), atol=1e-6)


def test_triangles_without_a_material_are_named_before_rendering(tmp_path, caplog):
    """A primitive without a material is glTF's default, a rough metal: said once when the assets are checked,
    and in what scene.info.assets records of it; an asset whose parts all have materials says nothing."""
    import logging

    from clearstereo.scenes.worlds.assets import check_assets

    (tmp_path / "ok").mkdir()
    (tmp_path / "bare").mkdir()
    write_glb(tmp_path / "ok" / "a.glb")
    write_glb(tmp_path / "bare" / "post.glb", post_material=None)
    with caplog.at_level(logging.WARNING, logger="clearstereo"):
        check_assets(str(tmp_path / "ok"))
        assert caplog.records == []
        check_assets(str(tmp_path / "bare"))
    (record,) = caplog.records
    assert "post.glb: 24 triangles have no material" in record.getMessage() and "rough metal, Booster class 2" in record.getMessage()
    assert NO_MATERIAL in material_groups(tmp_path / "bare" / "post.glb")


def _asset_cfg(asset_dir, w=64, h=48):
    data = preset("tabletop")
    data["objects"] = {**data.get("objects", {}), "families": {"asset": 1.0}, "asset_dir": str(asset_dir), "count": [2, 2]}
    return from_dict(SceneConfig, {**data, "width": w, "height": h})


def test_assets_in_a_scene_have_exact_labels(tmp_path):
    (tmp_path / "assets").mkdir()
    write_glb(tmp_path / "assets" / "stand.glb")
    cfg = _asset_cfg(tmp_path / "assets", 96, 64)
    scene = scene_rand(sample_seed(2, 0), cfg)
    assert scene.to_json() == scene_rand(sample_seed(2, 0), cfg).to_json()
    parts = [o for o in scene.objects if o.family == "asset"]
    assert len(parts) == 6  # two assets of three materials each
    kinds = sorted(scene.materials[o.material].kind for o in parts)
    assert kinds == ["conductor", "conductor", "dielectric", "dielectric", "diffuse", "diffuse"]
    record = scene.info["assets"]["stand"]
    assert record["scale"] == 1.0 and [m["class"] for m in record["materials"]] == [0, 2, 3]
    assert record["up"].startswith("+y") and len(record["sha256"]) == 16
    # resting on the table: the lowest point of each asset 0.5 mm above its top
    lowest: dict[str, float] = {}
    for o, m in zip(scene.objects, scene.world_meshes()):
        if o.family == "asset":
            asset = o.name.rsplit("_", 1)[0]
            lowest[asset] = min(lowest.get(asset, np.inf), float(m.vertices[:, 2].min()))
    assert len(lowest) == 2 and all(z == pytest.approx(0.0005, abs=1e-6) for z in lowest.values()), lowest
    assert {p for p, _ in scene.user_files()} == {str((tmp_path / "assets" / "stand.glb").resolve())}
    assert_first_surface_matches_brute_force(scene)


def test_a_dataset_of_assets_renders_carries_them_and_checks(tmp_path):
    (tmp_path / "assets").mkdir()
    write_glb(tmp_path / "assets" / "stand.glb")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(
        f"preset: tabletop\nscene:\n  objects:\n    families: {{asset: 1.0, glassware: 1.0}}\n    asset_dir: {tmp_path / 'assets'}\n"
    )
    out = tmp_path / "ds"
    args = (
        "render",
        "--config",
        cfg,
        "--num-scenes",
        "1",
        "--width",
        "64",
        "--height",
        "48",
        "--spp",
        "4",
        "--out",
        out,
    )
    res = run_cli(*args)
    assert res.returncode == 0, res.stderr
    scene = json.loads((out / "scenes" / "000000" / "scene.json").read_text())
    paths = {o["shape"]["params"]["path"] for o in scene["objects"] if o["shape"]["kind"] == "gltf"}
    assert paths and all(p.startswith("../../assets/") and (out / "scenes" / "000000" / p).is_file() for p in paths)
    assert run_cli("check", out).returncode == 0


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: write_glb(p, extensions_required=("KHR_draco_mesh_compression",)), "needs KHR_draco_mesh_compression"),
        (lambda p: write_glb(p, mode=1), "lines; only TRIANGLES"),
        (lambda p: p.write_bytes(b"glTF\x02\x00\x00\x00"), "truncated GLB"),
        (lambda p: p.write_text('{"asset": {"version": "1.0"}}'), "glTF 1.0; version 2.0 expected"),
    ],
)
def test_bad_assets_are_one_line(tmp_path, make, message):
    (tmp_path / "assets").mkdir()
    make(tmp_path / "assets" / "bad.glb")
    with pytest.raises(GltfError, match=message):
        material_groups(tmp_path / "assets" / "bad.glb")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(f"preset: tabletop\nscene:\n  objects:\n    families: {{asset: 1.0}}\n    asset_dir: {tmp_path / 'assets'}\n")
    res = run_cli("render", "--config", cfg, "--num-scenes", "1", "--width", "64", "--height", "48", "--out", tmp_path / "ds")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "scene.objects.asset_dir" in res.stderr and message.split(";")[0] in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "ds").exists()


def test_blender_and_mitsuba_render_an_asset_texture_alike(tmp_path):
    """The base colour image inside the GLB reaches both renderers the same way up: the textured top of the plinth,
    facing the camera, agrees pixel by pixel within the renderers' own noise."""
    pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")
    from conftest import make_scene, rig

    from clearstereo.render.backends import make_backend
    from clearstereo.scenes.description.scene import Environment, Shape, trs

    path = write_glb(tmp_path / "a.glb")
    painted, _ = gltf_material(read_gltf(path), 0)
    plinth = Shape("gltf", {"path": str(path), "material": 0, "scale": 1.0})
    scene = make_scene(
        [(plinth, "painted", trs((0.0, 0.0, 0.5), np.diag([1.0, -1.0, -1.0])))],  # its top towards the camera
        materials={"painted": painted},
        r=rig(width=64, height=48, f=120.0, baseline=0.05),
        env=Environment(kind="constant", color=(1.0, 1.0, 1.0), intensity=1.0),
    )
    meshes = scene.world_meshes()
    mask = compute_gt(scene)
    a = make_backend("mitsuba", spp=64).render(scene, meshes, seed=0)["left"][mask]
    b = make_backend("mitsuba", spp=64).render(scene, meshes, seed=5)["left"][mask]
    c = make_backend("blender", spp=64).render(scene, meshes, seed=0)["left"][mask]
    noise = np.abs(a - b).mean()
    assert np.abs(a - c).mean() < 1.5 * noise + 1e-3, (np.abs(a - c).mean(), noise)
    assert np.allclose(a.mean(0), c.mean(0), rtol=0.05)
    assert a[:, 0].mean() > a[:, 2].mean()  # three quarters of the image are red


def compute_gt(scene):
    from clearstereo.groundtruth import compute_ground_truth

    return compute_ground_truth(scene).depth_left > 0


def test_assets_stand_in_rooms_where_the_camera_sees_them(tmp_path):
    """In the room preset the user's assets are placed right after the glass (their share of the rest), so that
    they find room in view of the camera before the clutter: over three rooms, at least three of them are seen."""
    (tmp_path / "assets").mkdir()
    write_glb(tmp_path / "assets" / "stand.glb")
    data = preset("room")
    data["objects"] = {**data["objects"], "asset_dir": str(tmp_path / "assets"), "families": {**data["objects"]["families"], "asset": 2.0}}
    cfg = from_dict(SceneConfig, {**data, "width": 96, "height": 54})
    seen = 0
    for i in range(3):
        scene = scene_rand(sample_seed(1, i), cfg)
        names = [o.name.rsplit("_", 1)[0] for o in scene.objects if o.family == "asset"]
        if names:
            inst = compute_gt_instances(scene)
            seen += len({scene.objects[k].name.rsplit("_", 1)[0] for k in inst if scene.objects[k].family == "asset"})
    assert seen >= 3


def compute_gt_instances(scene):
    from clearstereo.groundtruth import compute_ground_truth

    inst = compute_ground_truth(scene).instance_left.astype(int) - 1
    return set(np.unique(inst[inst >= 0]).tolist())
