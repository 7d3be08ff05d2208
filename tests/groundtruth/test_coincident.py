"""Labels exact where surfaces touch: every face along a ray is found however close it lies behind the previous
one, and none is counted twice. Each case against a closed form or a float64 brute-force walk over every
triangle (tests/reference_walk.py)."""

import numpy as np
from brute_force import TOL_PX
from conftest import GLASS, MATTE, make_scene, rig
from reference_walk import brute_force_layers, compare_layers

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.spec import Material
from clearstereo.scenes.description.scene import Shape, look_at, trs
from clearstereo.scenes.samplers.vessels import vessel_parts

WATER = Material(kind="dielectric", ior=1.33)
METAL = Material(kind="conductor", color=(0.8, 0.8, 0.8), roughness=0.1)


def _disp(r, z):
    return r.fx * r.baseline / np.asarray(z, dtype=np.float64)


def test_two_glass_sheets_one_micrometre_apart_are_four_layers():
    """Two 1 mm sheets facing the camera with a 1 um gap, a wall behind: 4 glass faces, then the wall (the old
    walk restarted 10 um past each hit and lost the gap's far side)."""
    r = rig(width=16, height=12, f=20.0, baseline=0.1)
    z = [1.0, 1.001, 1.001001, 1.002001]
    sheets = [
        (Shape("box", {"size": [2.0, 2.0, z[1] - z[0]]}), "glass", trs((0, 0, (z[0] + z[1]) / 2))),
        (Shape("box", {"size": [2.0, 2.0, z[3] - z[2]]}), "glass", trs((0, 0, (z[2] + z[3]) / 2))),
        (Shape("box", {"size": [8.0, 8.0, 0.1]}), "matte", trs((0, 0, 3.05))),
    ]
    scene = make_scene(sheets, r=r)
    gt = compute_ground_truth(scene)
    meshes = scene.world_meshes()
    planes = [float(m.vertices[:, 2].min()) for m in meshes[:2]] + [float(m.vertices[:, 2].max()) for m in meshes[:2]]
    want = _disp(r, sorted(planes) + [3.0])  # the float32 vertices' planes, fronto-parallel: depth = plane z
    got = gt.layers_disp[:, 6, 8]
    assert (got > 0).sum() == 5
    assert np.abs(got[:5] - want).max() <= TOL_PX
    assert list(gt.layers_instance[:5, 6, 8]) == [1, 1, 2, 2, 3]
    assert gt.disp_left_behind[6, 8] == got[4]


def test_pane_flush_with_its_frame_bar_behind_is_the_bar_face():
    """A glass pane ending flush with an opaque frame bar (their faces 0.1 um apart after float32 rounding), seen
    obliquely so rays leave the pane through its end face: the next surface is the bar's inner face, not its
    hidden far face."""
    pose = look_at((0.0, 0.0, 0.0), (0.3, 0.0, 1.0), up=(0.0, -1.0, 0.0))  # at the pane's end, from its side
    r = rig(width=64, height=48, f=3000.0, baseline=0.06, pose=pose)
    pane = (Shape("box", {"size": [0.6, 0.5, 0.008]}), "glass", trs((0.0, 0.0, 1.0)))
    bar = (Shape("box", {"size": [0.025, 0.55, 0.025]}), "metal", trs((0.3 + 0.0125 + 1e-7, 0.0, 1.0)))
    back = (Shape("box", {"size": [6.0, 6.0, 0.1]}), "matte", trs((0.0, 0.0, 2.5)))
    scene = make_scene([pane, bar, back], materials={"glass": GLASS, "metal": METAL, "matte": MATTE}, r=r)
    meshes = scene.world_meshes()
    gap = float(meshes[1].vertices[:, 0].min() - meshes[0].vertices[:, 0].max())
    assert 0 < gap < 2e-7  # the two faces are as close as float32 lets them be
    gt = compute_ground_truth(scene, meshes)
    ref = brute_force_layers(scene, meshes)
    compare_layers(gt, ref, r)
    # the case is exercised: pixels whose ray leaves the pane and stops on the bar's inner face (x = its min)
    o, d = r.pixel_rays("left")
    x_inner = float(meshes[1].vertices[:, 0].min())
    on_bar = (gt.layers_instance == 2).any(0).ravel() & (gt.instance_left.ravel() == 1)
    assert on_bar.sum() >= 5
    z_face = (x_inner - o[on_bar, 0]) / d[on_bar, 0]
    assert np.abs(gt.disp_left_behind.ravel()[on_bar] - _disp(r, z_face)).max() <= TOL_PX


def test_liquid_free_surface_meeting_the_wall_at_the_rim():
    """A tumbler filled with water seen from above, zoomed onto the ring where the free surface meets the inner
    wall (pixels a few micrometres apart): every layer equals the brute-force walk."""
    vessel, wetted, surface = vessel_parts([0, 0.05, 0.1], [0.03, 0.031, 0.033], 0.002, 0.008, 0.06, n=24)
    rim = np.array([surface[0][0], 0.0, surface[0][1]])  # where the free surface meets the wall (a ring vertex)
    eye = rim + np.array([-0.05, 0.0, 0.3])
    # zoomed in (a baseline as small, so disparities stay in the range where float32 holds 1e-4 px)
    r = rig(width=40, height=40, f=2.0e5, baseline=1e-5, pose=look_at(eye, rim, up=(0.0, 1.0, 0.0)))
    mats = {
        "matte": MATTE,
        "glass": GLASS,
        "water": WATER,
        "water_in_glass": Material(kind="dielectric", ior=1.33, ext_ior=1.5),
    }
    objects = [
        (Shape("quad", {"size": [2.0, 2.0]}), "matte", trs((0, 0, -5e-4))),
        (Shape("revolve", {"profile": vessel, "segments": 64, "outward": "right"}), "glass", trs()),
        (Shape("revolve", {"profile": wetted, "segments": 64, "outward": "right"}), "water_in_glass", trs()),
        (Shape("revolve", {"profile": surface, "segments": 64, "outward": "right"}), "water", trs()),
    ]
    scene = make_scene(objects, materials=mats, r=r)
    meshes = scene.world_meshes()
    gt = compute_ground_truth(scene, meshes)
    ref = brute_force_layers(scene, meshes)
    compare_layers(gt, ref, r)
    layers = set(map(tuple, gt.layers_instance.reshape(len(gt.layers_instance), -1).T))
    assert any(4 in seq and 2 in seq for seq in layers)  # some rays cross both the wall and the free surface


def test_thin_glass_at_a_grazing_angle_keeps_both_walls():
    """A glass tube with 2 um walls seen towards its silhouette: rays enter and leave the wall within the old
    restart distance (10 um); every crossing is a layer, as in the brute-force walk."""
    ri = 0.049998
    tube = [[0.05, 0.0], [0.05, 0.2], [0.05, 0.2], [ri, 0.2], [ri, 0.2], [ri, 0.0], [ri, 0.0], [0.05, 0.0]]
    eye = np.array([0.0, -1.0, 0.1])
    r = rig(width=96, height=8, f=2.0e4, baseline=1e-3, pose=look_at(eye, (0.0495, 0.0, 0.1), up=(0.0, 0.0, -1.0)))
    objects = [
        (Shape("revolve", {"profile": tube, "segments": 256}), "glass", trs()),
        (Shape("box", {"size": [4.0, 0.1, 4.0]}), "matte", trs((0.0, 1.0, 0.0))),
    ]
    scene = make_scene(objects, r=r)
    meshes = scene.world_meshes()
    gt = compute_ground_truth(scene, meshes)
    ref = brute_force_layers(scene, meshes)
    compare_layers(gt, ref, r)
    assert ((gt.layers_instance == 1).sum(0) >= 4).sum() >= 100  # rays through both walls of the tube


def test_a_ray_through_a_shared_edge_crosses_the_face_once():
    """A glass box whose front quad's diagonal passes through pixel centres: those rays hit both triangles of the
    quad at one point, which is one surface (front, back, wall: 3 layers)."""
    r = rig(width=33, height=33, f=30.0, baseline=0.1)
    objects = [
        (Shape("box", {"size": [1.0, 1.0, 0.2]}), "glass", trs((0, 0, 2.1))),
        (Shape("box", {"size": [6.0, 6.0, 0.1]}), "matte", trs((0, 0, 4.05))),
    ]
    gt = compute_ground_truth(make_scene(objects, r=r))
    inside = np.abs(np.arange(33) - 16) <= 6  # rays that cross the box (half width 0.5 at z = 2 to 2.2)
    for i in np.nonzero(inside)[0]:
        for j in (i, 32 - i):  # both diagonals
            got = gt.layers_disp[:, i, j]
            assert (got > 0).sum() == 3, (i, j, got)
            assert np.abs(got[:3] - _disp(r, [2.0, 2.2, 4.0])).max() <= TOL_PX


def _layered_container():
    """A container with oil floating on water, capped, built by the room's builder from the default templates."""
    from clearstereo.materials.library import load_library
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.scene import Environment, Scene
    from clearstereo.scenes.samplers.builder import Builder
    from clearstereo.scenes.samplers.vessels import container_rand

    cfg = SceneConfig()
    for seed in range(200):  # the first seed that gives a capped bottle or jar with a floating layer
        kind, parts = container_rand(np.random.default_rng(seed), filled=1.0, layered=1.0, capped=1.0)
        if any(p.role == "cap" for p in parts):
            break
    b = Builder(cfg, load_library(cfg.materials.library), np.random.default_rng(1))
    b.add_parts("c", parts, trs((0, 0, 1.0)))
    scene = Scene(rig=rig(width=16, height=16, f=20.0), objects=b.objects, materials=b.materials, environment=Environment())
    return scene, {o.name: scene.materials[o.material] for o in scene.objects}


# Each interface of a capped container with oil on water: (inside, outside) as template names; None = air.
INTERFACES = {
    "c": ("vessel", None),  # glass | air (outside and the rim, above the oil)
    "c_floating": ("floating", "vessel"),  # oil | glass
    "c_floating_surface": ("floating", None),  # oil | air
    "c_liquid": ("liquid", "vessel"),  # water | glass
    "c_liquid_surface": ("liquid", "floating"),  # water | oil
}


def test_every_interface_knows_both_sides():
    scene, mats = _layered_container()
    ior = {"vessel": mats["c"].ior, "floating": mats["c_floating_surface"].ior, "liquid": mats["c_liquid"].ior, None: 1.0}
    assert len({ior["vessel"], ior["floating"], ior["liquid"]}) == 3
    for name, (inside, outside) in INTERFACES.items():
        assert (mats[name].ior, mats[name].ext_ior) == (ior[inside], ior[outside]), name
    cap = mats["c_cap"]
    assert cap.kind != "dielectric" or cap.ext_ior == 1.0  # a cap rests on the rim over an air gap
    assert [o.family for o in scene.objects].count("liquid") == 4


def test_both_backends_receive_each_interface_with_its_two_indices():
    """Mitsuba: the loaded shapes' dielectric BSDFs (int_ior / ext_ior as eta). Cycles: the Glass node's relative
    index of each object."""
    import pytest

    from clearstereo.render.backends import make_backend

    scene, mats = _layered_container()
    meshes = scene.world_meshes()
    want = {name: mats[name].ior / mats[name].ext_ior for name in INTERFACES}
    be = make_backend("mitsuba", spp=1)
    d = be.scene_dict(scene, meshes)
    got = {}
    for k, obj in enumerate(scene.objects):
        shape = d.get(f"obj{k:05d}")
        if obj.name in want:
            got[obj.name] = float(be.mi.traverse(shape.bsdf())["eta"])
    assert got == pytest.approx(want, rel=1e-6)
    for name in want:
        spec = be.bsdf(mats[name])
        assert (spec["int_ior"], spec["ext_ior"]) == (mats[name].ior, mats[name].ext_ior)
    bpy = pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    bl = make_backend("blender", spp=1)
    bl.build(scene, meshes)
    got = {}
    for o in bpy.data.objects:
        name = o.name.split("_", 1)[-1]
        if name in want:
            glass = next(n for n in o.active_material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfGlass")
            got[name] = glass.inputs["IOR"].default_value
    assert got == pytest.approx(want, rel=1e-6)
