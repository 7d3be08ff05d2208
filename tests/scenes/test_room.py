"""The room preset and what it puts in a room: liquids inside glass, compound objects, indoor materials."""

import functools
import json
import shutil

import numpy as np
import pytest
from brute_force import TOL_PX, assert_first_surface_matches_brute_force, brute_force_depth
from conftest import MATTE, make_scene, rig, run_cli, tumbler

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.spec import Material, Texture
from clearstereo.scenes.description.scene import Light, Shape, look_at, trs
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers.vessels import container_rand

WATER = Material(kind="dielectric", ior=1.33)
GLASS = Material(kind="dielectric", ior=1.5)


def test_liquid_profiles_share_the_glass_wall_and_close_the_liquid():
    empty = tumbler(None)[0]
    vessel, wetted, surface = tumbler(0.06)
    # The glass above the fill line plus the liquid's glass-side face are exactly the empty glass's boundary.
    assert vessel[-1] == wetted[-1] == surface[0]  # one ring joins all three: no gap, nothing doubled
    ring = tuple(vessel[-1])
    rebuilt = [tuple(p) for p in vessel + wetted[::-1][1:]]  # the wetted face, walked back, continues the glass
    assert rebuilt.count(ring) == 1 and [p for p in rebuilt if p != ring] == [tuple(p) for p in empty]
    # The liquid (wetted face + free surface) is a closed solid with outward normals: positive volume, and the
    # expected amount of water (a cylinder of inner radius 27 mm from the inner bottom to the fill line).
    liquid = [build_mesh("revolve", {"profile": p, "segments": 96, "outward": "right"}) for p in (wetted, surface)]
    volume = sum(m.signed_volume() for m in liquid)
    assert volume == pytest.approx(np.pi * 0.027**2 * (0.06 - 0.01), rel=2e-3)
    glass = build_mesh("revolve", {"profile": vessel, "segments": 96, "outward": "right"})
    # seen from the glass, the wetted face points into it: glass = its open part minus the liquid's face
    assert (glass.signed_volume() - liquid[0].signed_volume()) == pytest.approx(
        build_mesh("revolve", {"profile": empty, "segments": 96}).signed_volume(), rel=1e-9
    )


def _filled_scene():
    """A tumbler filled to 6 cm on a table, seen from straight above its axis."""
    r = rig(width=48, height=48, f=60.0, baseline=0.05, pose=look_at((0.0, 0.0, 0.6), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)))
    vessel, wetted, surface = tumbler(0.06)
    mats = {"matte": MATTE, "glass": GLASS, "water": WATER, "water_in_glass": Material(kind="dielectric", ior=1.33, ext_ior=1.5)}
    scene = make_scene(
        [
            (Shape("quad", {"size": [2.0, 2.0]}), "matte", trs((0, 0, 0))),
            (Shape("revolve", {"profile": vessel, "segments": 64, "outward": "right"}), "glass", trs((0, 0, 5e-4))),
            (Shape("revolve", {"profile": wetted, "segments": 64, "outward": "right"}), "water_in_glass", trs((0, 0, 5e-4))),
            (Shape("revolve", {"profile": surface, "segments": 64, "outward": "right"}), "water", trs((0, 0, 5e-4))),
        ],
        materials=mats,
        r=r,
    )
    return scene, r


def test_liquid_ground_truth_first_surface_and_behind_closed_form():
    scene, r = _filled_scene()
    gt = compute_ground_truth(scene)
    c = r.height // 2
    centre = np.zeros((r.height, r.width), bool)
    centre[c - 2 : c + 2, c - 2 : c + 2] = True  # pixels whose rays meet the free surface inside the glass
    # first surface: the water's free surface, z = 0.06 (+ the table gap) under a camera at 0.6 looking down
    assert np.abs(gt.depth_left[centre] - (0.6 - 0.06 - 5e-4)).max() < 1e-6
    # behind: through the water, its glass-side face, the glass bottom, to the table at z = 0
    assert np.abs(gt.disp_left_behind[centre] - r.fx * r.baseline / 0.6).max() <= TOL_PX
    assert (gt.class_left[centre] == 3).all()
    # every first-surface depth equals a brute-force ray-triangle reference on the same triangles
    o, d = r.pixel_rays("left")
    tris = np.concatenate([m.triangles for m in scene.world_meshes()])
    ref = brute_force_depth(tris, o, d).reshape(r.height, r.width)
    hit = np.isfinite(ref)
    assert np.abs(gt.disp_left[hit] - r.fx * r.baseline / ref[hit]).max() <= TOL_PX


def test_liquid_interface_uses_the_relative_index_in_both_backends():
    from clearstereo.render.backends import make_backend

    inner = Material(kind="dielectric", ior=1.33, ext_ior=1.5)
    d = make_backend("mitsuba", spp=1).bsdf(inner)
    assert d["int_ior"] == 1.33 and d["ext_ior"] == 1.5
    bpy = pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    be = make_backend("blender", spp=1)
    mat = be._material("m_inner", inner)
    glass = next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfGlass")
    assert glass.inputs["IOR"].default_value == pytest.approx(1.33 / 1.5, rel=1e-6)
    bpy.data.materials.remove(mat)


@pytest.mark.parametrize("sampler", [container_rand])
def test_compound_objects_are_exact_against_brute_force(sampler):
    """Every part of a sampled container: ray-cast depth equals brute force (the everyday families:
    tests/scenes/test_everyday.py)."""
    rng = np.random.default_rng(4)
    r = rig(width=40, height=40, f=45.0, baseline=0.05, pose=look_at((0.0, -0.35, 0.25), (0.0, 0.0, 0.06)))
    objects, mats = [], {"matte": MATTE}
    for _ in range(3):
        kind, parts = sampler(rng)
        for part in parts:
            mats[f"m{len(objects)}"] = MATTE
            objects.append((part.shape, f"m{len(objects)}", trs(part.offset)))
        assert parts[0].family == "glassware"
        assert_first_surface_matches_brute_force(make_scene(objects, materials=mats, r=r))
        objects, mats = [], {"matte": MATTE}


def test_containers_hold_liquid_caps_and_labels_with_their_families():
    rng = np.random.default_rng(0)
    families, relative = set(), 0
    for _ in range(60):
        _, parts = container_rand(rng)
        families |= {p.family for p in parts}
        relative += sum(p.outside_of is not None for p in parts)
    assert {"glassware", "liquid", "cap", "label"} <= families and relative > 10


@pytest.mark.parametrize("kind", ["wood", "marble", "tiles", "brick", "fabric", "plaster", "paper"])
def test_indoor_textures_are_deterministic_varied_and_tileable(kind):
    from clearstereo.materials.textures import texture_image

    tex = Texture(kind=kind, scale=4, seed=9, colors=((0.05, 0.05, 0.05), (0.8, 0.7, 0.6)))
    a, b = texture_image(tex), texture_image(tex)
    assert np.array_equal(a, b) and a.shape == (256, 256, 3) and a.dtype == np.float32
    assert a.std() > 0.03 and a.min() >= 0.0 and a.max() <= 0.81
    assert not np.array_equal(a, texture_image(Texture(kind=kind, scale=4, seed=10, colors=tex.colors)))


def test_room_preset_renders_rooms_that_pass_check(tmp_path):
    out = tmp_path / "room"
    res = run_cli(
        "render", "--preset", "room", "--num-scenes", 3, "--width", 160, "--height", 96, "--spp", 8, "--seed", 1, "--out", out, "--quiet"
    )
    assert res.returncode == 0, res.stderr
    assert run_cli("check", out).returncode == 0  # the sensor's noise on: the photometric test still passes ...
    from PIL import Image

    shifted = tmp_path / "shifted"
    shutil.copytree(out, shifted)
    for folder in (shifted / "scenes").iterdir():  # ... and still finds a right view 2 px off
        right = np.asarray(Image.open(folder / "right.png"))
        Image.fromarray(np.roll(right, 2, axis=1)).save(folder / "right.png")
    res = run_cli("check", shifted)
    assert res.returncode == 1 and "photometric:" in res.stdout, res.stdout
    families = set()
    for folder in sorted((out / "scenes").iterdir()):
        scene = json.loads((folder / "scene.json").read_text())
        families |= {o["family"] for o in scene["objects"]}
        assert scene["info"]["layout"] == "room" and scene["info"]["exposure"] == "metered"
        meta = json.loads((folder / "meta.json").read_text())
        assert 1e-4 <= meta["exposure"] <= 1e4 and meta["exposure_ev"] == scene["info"]["camera"]["exposure_ev"]
    assert {"floor", "wall", "furniture"} <= families
    # the same seed again: the same scene files, the same images and byte-identical ground truth
    again = tmp_path / "again"
    res = run_cli(
        "render", "--preset", "room", "--num-scenes", 3, "--width", 160, "--height", 96, "--spp", 8, "--seed", 1, "--out", again, "--quiet"
    )
    assert res.returncode == 0, res.stderr
    from clearstereo.sample_format import GT_FILES

    for folder in sorted((out / "scenes").iterdir()):
        for name in ("scene.json", "left.png", "right.png", *GT_FILES):  # images too: the sensor noise is seeded
            assert (folder / name).read_bytes() == (again / "scenes" / folder.name / name).read_bytes(), name


def test_room_scenes_rest_objects_on_their_supports():
    from clearstereo.groundtruth.intersect import compound_of
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.families import FAMILIES as SAMPLED_FAMILIES
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, {**preset("room"), "width": 96, "height": 54})
    resting, families = 0, set()
    for i in range(12):
        scene = scene_rand(sample_seed(0, i), cfg)
        meshes = dict(zip([o.name for o in scene.objects], scene.world_meshes()))
        tops = sorted(
            {round(float(m.vertices[:, 2].max()), 6) for n, m in meshes.items() if n.endswith("_top") or n in ("shelf", "counter_top")}
        )
        lowest: dict[str, float] = {}
        for o in scene.objects:  # each placed object's lowest point, over all its parts
            group = compound_of(o.name, set(meshes))
            lowest[group] = min(lowest.get(group, np.inf), float(meshes[o.name].vertices[:, 2].min()))
        for o in scene.objects:
            if o.name in lowest and o.family in SAMPLED_FAMILIES and o.family not in ("mirror", "pane") and "_" in o.name:
                zmin = lowest[o.name]
                assert any(abs(zmin - (t + 5e-4)) < 1e-3 for t in tops), (o.name, zmin, tops)  # within 1 mm of a top
                assert any(abs(zmin - (t + 5e-4)) < 1e-6 for t in tops), (o.name, zmin, tops)  # (in fact 0.5 mm above it)
                resting += 1
                families.add(o.family)
        # the rig stays inside the room
        w, d, h = scene.info["room"]["size"]
        eye = np.asarray(scene.rig.pose)[:3, 3]
        assert abs(eye[0]) < w / 2 and abs(eye[1]) < d / 2 and 0 < eye[2] < h
    assert resting >= 60 and len(families) >= 8, (resting, families)


def test_glass_doors_stand_on_the_floor_clear_of_furniture_and_their_ground_truth_is_exact():
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    data = preset("room")
    data["objects"]["glass_door_prob"] = 1.0
    cfg = from_dict(SceneConfig, {**data, "width": 40, "height": 24})
    doors = 0
    for i in range(12):
        scene = scene_rand(sample_seed(0, i), cfg)
        record = scene.info["room"]["glass_door"]  # asked with probability 1: placed, or why not
        if not record["placed"]:
            assert record["why"] and not any(o.family == "glass_door" for o in scene.objects)
            continue
        doors += 1
        meshes = dict(zip([o.name for o in scene.objects], scene.world_meshes()))
        pane = meshes["glass_door"].vertices
        assert abs(pane[:, 2].min() - 5e-4) < 1e-6  # standing on the floor, not in it
        assert scene.materials[next(o.material for o in scene.objects if o.name == "glass_door")].kind == "dielectric"
        assert {o.family for o in scene.objects if o.name.startswith(("glass_door", "door_frame"))} == {"glass_door", "frame"}
        lo, hi = pane.min(0), pane.max(0)
        for name, m in meshes.items():  # no furniture, object or occluder inside the pane's box
            if name.startswith(("glass_door", "door_frame", "floor", "wall", "ceiling", "window")):
                continue
            inside = ((m.vertices > lo) & (m.vertices < hi)).all(1)
            assert not inside.any(), name
        r = scene.rig
        o, d = r.pixel_rays("left")
        tris = np.concatenate([m.triangles for m in scene.world_meshes()])
        ref = brute_force_depth(tris, o, d).reshape(r.height, r.width)
        gt = compute_ground_truth(scene)
        hit = np.isfinite(ref)
        assert np.abs(gt.disp_left[hit] - r.fx * r.baseline / ref[hit]).max() <= TOL_PX
    assert doors >= 3


def test_room_lights_lamps_sun_and_sky_are_sampled_and_recorded():
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.scenes.samplers.lights import blackbody_rgb
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, preset("room"))
    kinds, suns = set(), 0
    for i in range(16):
        scene = scene_rand(sample_seed(0, i), cfg)
        # the lamps and spots are fixtures (lamps with a size): each records the light it was
        for light in [
            *scene.lights,
            *(
                Light(f["kind"].replace("bulb", "point"), tuple(f["intensity"]), temperature_k=f["temperature_k"])
                for f in scene.info.get("fixtures", [])
            ),
        ]:
            kinds.add(light.kind)
            assert light.temperature_k is not None
            c = np.asarray(light.color)  # a black body's colour times the strength: its chromaticity
            assert np.allclose(
                c / c.sum(), np.divide(blackbody_rgb(light.temperature_k), sum(blackbody_rgb(light.temperature_k))), atol=1e-5
            )
        sun = [light for light in scene.lights if light.kind == "sun"]
        if sun:
            suns += 1
            room = scene.info["room"]
            assert scene.environment.kind == "sky" and np.dot(scene.environment.sun_direction, sun[0].direction) == pytest.approx(-1.0)
            # a way in for the sun: no ceiling, or an open window
            assert not any(o.name == "ceiling" for o in scene.objects) or (room["window"] and not room["window"]["glazed"])
        emitters = [m for m in scene.materials.values() if m.kind == "emitter"]
        assert emitters and all(len(set(np.round(m.color, 9))) > 1 for m in emitters)  # coloured, not white
    assert kinds == {"point", "spot", "sun"} and suns >= 2


def test_lamps_without_a_colour_temperature_are_white():
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    data = preset("room")
    data["lights"].update(temperature_k=None, lamps=[2, 2], key=1.0)
    scene = scene_rand(sample_seed(0, 0), from_dict(SceneConfig, data))
    lamps = scene.info["fixtures"]  # two lamps and the key light, each made a fixture
    assert len(lamps) == 3 and all(f["temperature_k"] is None and len(set(f["intensity"])) == 1 for f in lamps)
    emitters = [scene.materials[o.material].color for o in scene.objects if o.name in {f["emitter"] for f in lamps}]
    assert len(emitters) == 3 and all(len(set(c)) == 1 for c in emitters)


def _rooms(n: int, **objects):
    """n rooms of the room preset with these objects fields (48x27), built once a session for each ask: the
    tests that check many rooms for different things share them."""
    return list(_built_rooms(n, tuple(sorted((k, repr(v)) for k, v in objects.items()))))


@functools.lru_cache(maxsize=4)
def _built_rooms(n: int, fields: tuple):
    import ast

    objects = {k: ast.literal_eval(v) for k, v in fields}
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    data = preset("room")
    data["objects"].update(objects)
    cfg = from_dict(SceneConfig, {**data, "width": 48, "height": 27})
    return tuple(scene_rand(sample_seed(3, i), cfg) for i in range(n))


def test_the_cut_check_finds_a_frame_in_the_floor_and_passes_flush_contact():
    from clearstereo.groundtruth.intersect import cuts

    floor = (Shape("quad", {"size": [4.0, 4.0]}), "matte", trs())
    bar = (Shape("box", {"size": [0.025, 0.025, 2.0]}), "matte", trs((0, 0, 1.0 - 0.0245)))  # 24.5 mm into the floor
    found = cuts(make_scene([floor, bar]))
    assert len(found) == 1 and abs(found[0].depth - 0.0245) < 1e-4
    flush = [
        (Shape("box", {"size": [0.6, 0.008, 1.8]}), "glass", trs((0, 0, 0.9005))),  # a pane on the floor
        (Shape("box", {"size": [0.025, 0.025, 1.825]}), "matte", trs((0.3125, 0, 0.9130))),  # its bar, flush
        (Shape("box", {"size": [0.1, 0.1, 0.02]}), "matte", trs((1.0, 1.0, 0.7))),  # a table top ...
        (Shape("box", {"size": [0.03, 0.03, 0.69]}), "matte", trs((1.0, 1.0, 0.345))),  # ... and its leg under it
    ]
    assert cuts(make_scene([floor, *flush])) == []


def test_rooms_hold_together_over_50_rooms():
    """No two solid parts of a room cut through each other (mesh test), every light is inside the room and
    faces into it, and one family name per kind of object (an empty container is glassware)."""
    from clearstereo.groundtruth.intersect import cuts

    rooms = _rooms(50, glass_door_prob=1.0, occluder_prob=1.0, layered_prob=0.5)
    for k, scene in enumerate(rooms):
        assert cuts(scene) == [], k
        w, d, h = scene.info["room"]["size"]
        box = np.array([w / 2, d / 2])
        for obj, mesh in zip(scene.objects, scene.world_meshes()):
            if obj.family == "light":
                v = mesh.vertices
                assert (np.abs(v[:, :2]) < box).all() and (v[:, 2] > 0).all() and (v[:, 2] < h).all(), (k, obj.name)
                n = np.cross(*(mesh.triangles[0, 1:] - mesh.triangles[0, 0]))
                assert obj.shape.kind != "quad" or n[2] < 0, (k, obj.name)  # a ceiling panel emits down into the room
        for light in scene.lights:
            if light.kind != "sun":
                p = np.asarray(light.position)
                assert (np.abs(p[:2]) < box).all() and 0 < p[2] < h, (k, light)
        for obj in scene.objects:
            if "container" in obj.name and obj.name.rsplit("_", 1)[-1] in (
                "tumbler",
                "jar",
                "bottle",
                "wine_glass",
                "beaker",
                "flask",
                "carafe",
            ):
                assert obj.family == "glassware", obj.name
    assert sum(any(o.name.endswith("_floating") for o in s.objects) for s in rooms) >= 3  # oil on water occurs


def test_a_door_asked_for_always_is_placed_or_the_scene_says_why(tmp_path):
    rooms = _rooms(50, glass_door_prob=1.0, occluder_prob=1.0, layered_prob=0.5)[:16]  # the cut test's rooms
    records = [s.info["room"]["glass_door"] for s in rooms]
    assert all(r["placed"] or r["why"] for r in records)
    assert 0 < sum(r["placed"] for r in records) < 16
    out = tmp_path / "ds"
    res = run_cli(
        "render", "--preset", "room", "--out", out, "--num-scenes", 6, "--spp", 1, "--width", 32, "--height", 18,
        "--set", "scene.objects.glass_door_prob=1.0", "--quiet",
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    res = run_cli("check", out)
    stats = run_cli("stats", out, "--out", tmp_path / "st")
    assert stats.returncode == 0, stats.stderr
    rec = json.loads((tmp_path / "st" / "stats.json").read_text())["placements"]["glass_door"]
    assert rec["asked"] == 6 and rec["placed"] + sum(rec["not placed"].values()) == 6
    if rec["placed"] < 6:
        assert f"NOTE: glass door asked for in 6 samples, placed in {rec['placed']}" in res.stdout


GLASS_PARTS = ("glassware", "shaped_glass", "solid_glass", "clear_plastic")  # the part families of the glass placed


def test_table_side_rig_frames_a_cluster_of_glass_and_nothing_floats():
    """The room default: the rig stands 0.3-1.2 m from the objects' cluster, 0.1-0.6 m above the support, looking
    down; every object rests on a support (lowest point within 1 mm of its top) and the occluder is one of them;
    transparent objects fill a large share of the frame."""
    rooms = _rooms(50, glass_door_prob=1.0, occluder_prob=1.0, layered_prob=0.5)  # the rooms the cut test checks
    shares, in_view, occluders = [], [], 0
    for k, scene in enumerate(rooms):
        meshes = dict(zip([o.name for o in scene.objects], scene.world_meshes()))
        tops = sorted({round(float(m.vertices[:, 2].max()), 6) for n, m in meshes.items() if n.endswith("_top") or n in ("shelf",)})
        heads = {o.name for o in scene.objects}
        from clearstereo.groundtruth.intersect import compound_of
        from clearstereo.scenes.description.families import FAMILIES as SAMPLED_FAMILIES

        lowest: dict[str, float] = {}  # each placed object's lowest point over all its parts
        for o in scene.objects:
            group = compound_of(o.name, heads)
            lowest[group] = min(lowest.get(group, np.inf), float(meshes[o.name].vertices[:, 2].min()))
        for o in scene.objects:
            if o.family in SAMPLED_FAMILIES and o.family != "mirror" and compound_of(o.name, heads) == o.name and "_" in o.name:
                assert any(abs(lowest[o.name] - t) <= 1e-3 for t in tops), (k, o.name, lowest[o.name], tops)
        occ = scene.info["room"]["occluder"]
        if occ and occ["placed"]:
            occluders += 1
            assert any(o.name.startswith("occluder_") for o in scene.objects)
        eye = np.asarray(scene.rig.pose)[:3, 3]
        target_dist = min(
            np.linalg.norm(eye[:2] - meshes[o.name].vertices[:, :2].mean(0)) for o in scene.objects if o.family in GLASS_PARTS
        )
        assert target_dist < 1.6, k
        gt = compute_ground_truth(scene)
        fam = np.array([o.family for o in scene.objects] + ["none"])
        transparent = np.array([scene.materials[o.material].transparent for o in scene.objects] + [False])
        inst = gt.instance_left.astype(int) - 1
        vessel = transparent[inst] & ~np.isin(fam[inst], ["window", "glass_door", "none"])
        shares.append(vessel.mean())
        in_view.append(len({compound_of(scene.objects[i].name, heads) for i in np.unique(inst[vessel])}))
    assert np.median(shares) >= 0.15, np.median(shares)
    assert np.mean(np.array(in_view) >= 3) >= 0.8, in_view
    assert occluders >= 15


def _photometric_margin(root) -> float:
    """1 - (mean |left - right warped by the true disparity|) / (the same at +-1 px), on matte pixels the right
    camera sees: how much the images themselves tell the true disparity from a wrong one."""
    from clearstereo import sample_format
    from clearstereo.dataset.check import sample_right_at

    at, off = [], []  # every such pixel of every sample (a sample may have none)
    for folder in sample_format.sample_folders(root):
        s = sample_format.load(folder, ["left", "right", "disp_left", "class_left", "occ_left"])
        left, disp = s["left"].astype(np.float64), s["disp_left"].astype(np.float64)
        mask = (s["class_left"] == 0) & (s["occ_left"] > 0) & (disp > 0)
        warped = {k: sample_right_at(s["right"].astype(np.float64), disp + k) for k in (-1.0, 0.0, 1.0)}
        for k, (w, ok) in warped.items():
            m = mask & ok & warped[-1.0][1] & warped[1.0][1]
            (at if k == 0 else off).append(np.abs(w - left).mean(axis=2)[m])
    return 1.0 - float(np.concatenate(at).mean()) / float(np.concatenate(off).mean())


def test_rooms_are_clean_by_default_and_their_images_tell_the_true_disparity(tmp_path):
    """The README's first command, smaller: denoised by default (the denoise extra is installed here), and the
    photometric error at the true disparity is at least 10 % below that at +-1 px; --no-denoise turns it off.
    (The renderer's noise, so without the camera's sensor noise, which the denoiser never sees; with it the room
    preset's samples still pass check's photometric test, test_room_preset_renders_rooms_that_pass_check.)"""
    pytest.importorskip("pyoidn", reason="the denoise extra is not installed")
    common = ["render", "--preset", "room", "--num-scenes", 3, "--spp", 16, "--width", 160, "--height", 90, "--quiet"]
    common += ["--set", "scene.camera.sensor.enabled=false"]
    assert run_cli(*common, "--out", tmp_path / "clean").returncode == 0
    assert run_cli(*common, "--out", tmp_path / "raw", "--no-denoise").returncode == 0
    meta = json.loads((tmp_path / "clean" / "scenes" / "000000" / "meta.json").read_text())
    assert meta["renderer"]["denoise"] == "oidn", meta["renderer"]
    clean, raw = _photometric_margin(tmp_path / "clean"), _photometric_margin(tmp_path / "raw")
    assert clean >= 0.10 and clean > raw, (clean, raw)


def test_the_room_shell_is_shaped_by_its_config_fields():
    """scene.room.* reach the sampler: sizes within their ranges, elements always or never there, and a
    bad value is refused by name."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import SchemaError, from_dict

    base = {**preset("room"), "width": 64, "height": 48}
    never = {"ceiling_prob": 0.0, "window_prob": 0.0, "counter_prob": 0.0, "shelf_prob": 0.0, "wall_mirror_prob": 0.0}
    always = {"ceiling_prob": 1.0, "window_prob": 1.0, "glazed_prob": 1.0, "shelf_prob": 1.0, "wall_mirror_prob": 1.0}
    for room, expect in ((never, False), (always, True)):
        cfg = from_dict(SceneConfig, {**base, "room": {**room, "width": [4.0, 4.2], "depth": [3.5, 3.6], "height": [2.6, 2.7]}})
        for i in range(4):
            scene = scene_rand(sample_seed(3, i), cfg)
            names = {o.name for o in scene.objects}
            w, d, h = scene.info["room"]["size"]
            assert 4.0 <= w <= 4.2 and 3.5 <= d <= 3.6 and 2.6 <= h <= 2.7
            for name in ("ceiling", "window", "shelf", "wall_mirror"):
                assert (name in names) is expect, (name, expect)
            assert (scene.info["room"]["window"] is not None) is expect
            if not expect:
                assert scene.info["room"]["supports"] == 1 and "counter_top" not in names
    with pytest.raises(SchemaError, match="room.wall_mirror_prob"):
        from_dict(SceneConfig, {**base, "room": {"wall_mirror_prob": 1.5}}, "scene")
    with pytest.raises(SchemaError, match="room.width"):
        from_dict(SceneConfig, {**base, "room": {"width": [1.0, 2.0]}}, "scene")


def test_an_opaque_room_stays_opaque_with_its_occluder():
    """Families left out are left out of the foreground occluder too (an opaque room, SceneFlow-like: no bottle
    standing in front); with none of the occluder families weighted there is no occluder, and the reason is kept."""
    families = {"mug": 1.0, "fruit": 1.0, "book": 0.5}
    rooms = _rooms(12, occluder_prob=1.0, glass_count=[0, 0], glass_door_prob=0.0, families=families)
    placed = [s.info["room"]["occluder"] for s in rooms if s.info["room"]["occluder"]["placed"]]
    assert placed and {o["family"] for o in placed} == {"mug"}
    assert all(o.family in (*families, None) or not o.name.startswith("occluder_") for s in rooms for o in s.objects)
    none = _rooms(2, occluder_prob=1.0, glass_count=[0, 0], families={"fruit": 1.0})
    assert all(not s.info["room"]["occluder"]["placed"] and "no occluder family" in s.info["room"]["occluder"]["why"] for s in none)


def test_most_rooms_have_a_key_light_from_the_side_several_times_the_fill():
    """The room's dominant light: placed in most rooms, from 40-140 degrees of azimuth off the camera, its
    irradiance at the objects key_ratio times the others' (recomputed here), moved to another side by each
    further lighting set-up; drawn from its own stream, so the objects and the other lights stay where they were."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.illumination import relight
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.scenes.samplers.lights import fill_irradiance
    from clearstereo.schema import from_dict

    data = {**preset("room"), "width": 48, "height": 27}
    data["lights"] = {**data["lights"], "lamp_radius": None, "key_radius": None}  # points: the key moves (fixtures stay)
    cfg = from_dict(SceneConfig, data)
    off = from_dict(SceneConfig, {**data, "lights": {**data["lights"], "key": 0.0}})
    placed = 0
    for i in range(16):
        seed = sample_seed(2, i)
        scene, plain = scene_rand(seed, cfg), scene_rand(seed, off)
        assert [o.transform for o in scene.objects] == [o.transform for o in plain.objects]
        rec = scene.info["key_light"]
        if not rec["placed"]:
            assert scene.lights == plain.lights
            continue
        placed += 1
        assert scene.lights[:-1] == plain.lights and rec["light"] == len(scene.lights) - 1
        key, target = scene.lights[-1], np.asarray(rec["target"])
        v = target - np.asarray(key.position)
        r = np.linalg.norm(v)
        e_key = float(np.asarray(key.color) @ [0.2126, 0.7152, 0.0722]) * max(-v[2] / r, 0.1) / r**2
        assert e_key == pytest.approx(rec["ratio"] * fill_irradiance(plain, target, "ceiling" in {o.name for o in scene.objects}), rel=1e-4)
        assert 3.0 <= rec["ratio"] <= 8.0 and 40.0 <= abs(rec["azimuth_from_camera_deg"]) <= 140.0
        if key.kind == "spot":
            assert np.allclose(key.direction, v / r, atol=1e-6)
        moved = relight(scene, seed, 1, cfg).lights[-1]
        a, b = (np.asarray(p)[:2] - target[:2] for p in (key.position, moved.position))
        turn = np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
        assert turn >= 60.0 - 1e-6, turn  # another side
    assert placed >= 10, placed


def test_lamps_with_a_size_are_fixtures_the_labels_see_and_nothing_else_moves():
    """The room's lamps and key light with a size (scenes.samplers.fixtures): each point lamp a bulb, each spot a
    disc in its shade, keeping its intensity (radiance x pi r^2 = I) and its place; drawn last from their own
    stream, so every other object, material and light is what it is without sizes, and the ground truth is
    byte-identical wherever no fixture is in view (the lamps hang under the ceiling and the key light stands beside
    the table, out of the camera's downward view: none is in view in these 12, nor in 60 of seed 3 at 160 x 90)."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.illumination import relight
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict, to_dict

    data = {**preset("room"), "width": 160, "height": 90}
    sized = from_dict(SceneConfig, data)
    points = from_dict(SceneConfig, {**data, "lights": {**data["lights"], "lamp_radius": None, "key_radius": None}})
    every_lamp_sized = 0
    for i in range(12):
        seed = sample_seed(3, i)
        a, b = scene_rand(seed, sized), scene_rand(seed, points)
        assert to_dict(scene_rand(seed, sized)) == to_dict(a)  # the same seed, the same fixtures
        n = len(b.objects)
        assert to_dict(a.objects[:n]) == to_dict(b.objects) and all(to_dict(a.materials[k]) == to_dict(m) for k, m in b.materials.items())
        assert a.lights == [light for light in b.lights if light.kind == "sun"]
        lamps = [light for light in b.lights if light.kind != "sun"]
        fixtures = a.info.get("fixtures", [])
        assert [f["kind"] for f in fixtures] == [{"point": "bulb", "spot": "spot"}[light.kind] for light in lamps]
        every_lamp_sized += not any(light.kind in ("point", "spot") for light in a.lights)
        names = [o.name for o in a.objects]
        for f, light in zip(fixtures, lamps):
            emitter = a.objects[names.index(f["emitter"])]
            m = a.materials[emitter.material]
            assert m.kind == "emitter" and np.allclose(np.asarray(m.color) * np.pi * f["radius"] ** 2, light.color, rtol=1e-5)
            at = np.asarray(emitter.transform)[:3, 3]  # where the lamp was, lowered where the ceiling is near
            assert np.allclose(at[:2], light.position[:2]) and at[2] <= light.position[2] + 1e-12
            assert at[2] + f["radius"] <= a.info["room"]["size"][2] - 0.05
            if light.kind == "spot":  # the shade opens along the spot's direction: local -z
                assert np.allclose(-np.asarray(emitter.transform)[:3, 2], light.direction, atol=1e-6)
                assert f"{f['emitter'][: -len('_emitter')]}_shade" in names
            lo, hi = (0.02, 0.12) if f["key"] else (0.02, 0.06)
            assert lo <= f["radius"] <= hi
        assert sum(f["key"] for f in fixtures) == int(bool(b.info["key_light"]["placed"]))
        for f in (f for f in fixtures if f["key"]):  # its other side: a lamp of its own, off until a set-up lights it
            key, other = (a.objects[names.index(f[k])] for k in ("emitter", "other_side"))
            target = np.asarray(b.info["key_light"]["target"])
            u, v = (np.asarray(o.transform)[:2, 3] - target[:2] for o in (key, other))
            assert np.degrees(np.arccos(u @ v / np.linalg.norm(u) / np.linalg.norm(v))) >= 60.0 - 1e-6
            lit = relight(a, seed, 1, sized)
            assert [a.materials[o.material].kind for o in (key, other)] == ["emitter", "diffuse"]
            assert [lit.materials[o.material].kind for o in (key, other)] == ["diffuse", "emitter"]
            ratio = np.asarray(lit.materials[other.material].color) / np.asarray(a.materials[key.material].color)
            assert np.allclose(ratio, ratio[0]) and 0.5 <= ratio[0] <= 1.5
        ga, gb = compute_ground_truth(a), compute_ground_truth(b)
        ids = np.unique(np.concatenate([ga.instance_left.ravel(), ga.layers_instance.ravel()]))
        assert not {names[j - 1] for j in ids if j > 0} & set(names[n:]), i  # no fixture in view here
        assert all(np.array_equal(getattr(ga, k), getattr(gb, k)) for k, v in vars(gb).items() if isinstance(v, np.ndarray)), i
    assert every_lamp_sized == 12
