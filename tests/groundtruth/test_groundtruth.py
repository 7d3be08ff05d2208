"""Ground truth against closed-form answers: planes, a triangulated sphere, glass layers, occlusion."""

import numpy as np
from brute_force import TOL_PX, brute_force_depth
from conftest import facing_camera, make_scene, rig

from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.scenes.description.scene import Shape, trs


def big_quad(z):
    return (Shape("quad", {"size": [50.0, 50.0]}), "matte", facing_camera(z))


def test_fronto_parallel_plane_both_views():
    r = rig(width=64, height=48, f=57.3, baseline=0.13)
    gt = compute_ground_truth(make_scene([big_quad(3.7)], r=r))
    expected = r.fx * r.baseline / 3.7
    for d in (gt.disp_left, gt.disp_right):
        assert np.abs(d - expected).max() <= TOL_PX
    assert np.abs(gt.depth_left - 3.7).max() <= 1e-6
    assert (gt.class_left == 0).all() and (gt.instance_left == 1).all()
    assert np.array_equal(gt.disp_left_behind, gt.disp_left)  # nothing transparent


def test_slanted_plane_closed_form():
    r = rig(width=40, height=30, f=35.0, baseline=0.2, cx=18.3, cy=16.1)
    # Plane through (0, 0, 4) with normal n (camera frame): n . X = n . (0, 0, 4).
    n = np.array([0.3, -0.2, -1.0])
    n /= np.linalg.norm(n)
    z_axis = -n
    x_axis = np.cross([0.0, 1.0, 0.0], z_axis)
    x_axis /= np.linalg.norm(x_axis)
    rot = np.stack([x_axis, np.cross(z_axis, x_axis), z_axis], 1)
    scene = make_scene([(Shape("quad", {"size": [40.0, 40.0]}), "matte", trs((0, 0, 4.0), rot))], r=r)
    gt = compute_ground_truth(scene)
    c = n @ np.array([0, 0, 4.0])
    jj, ii = np.meshgrid(np.arange(r.width) + 0.5, np.arange(r.height) + 0.5)
    d = np.stack([(jj - r.cx) / r.fx, (ii - r.cy) / r.fy, np.ones_like(jj)], -1)
    z = c / (d @ n)
    assert np.abs(gt.disp_left - r.fx * r.baseline / z).max() <= TOL_PX
    # Right view: the same plane seen from (B, 0, 0): n . (C + t d) = c.
    z_r = (c - n[0] * r.baseline) / (d @ n)
    assert np.abs(gt.disp_right - r.fx * r.baseline / z_r).max() <= TOL_PX


def test_triangulated_sphere_matches_ray_triangle_reference():
    r = rig(width=48, height=36, f=40.0, baseline=0.1)
    scene = make_scene([(Shape("sphere", {"radius": 0.8, "rings": 24, "segments": 48}), "matte", trs((0.1, -0.05, 3.0)))], r=r)
    meshes = scene.world_meshes()
    gt = compute_ground_truth(scene, meshes)
    o, d = r.pixel_rays("left")
    ref = brute_force_depth(meshes[0].triangles, o, d).reshape(r.height, r.width)
    hit = np.isfinite(ref)
    assert hit.sum() > 300
    assert np.array_equal(hit, gt.depth_left > 0)
    disp_ref = r.fx * r.baseline / ref[hit]
    assert np.abs(gt.disp_left[hit] - disp_ref).max() <= TOL_PX
    # And the triangulation is close to the analytic sphere (chord error only).
    centre = np.array([0.1, -0.05, 3.0])
    dd = d / np.linalg.norm(d, axis=1, keepdims=True)
    b = dd @ centre
    disc = b**2 - (centre @ centre - 0.8**2)
    t_sphere = (b - np.sqrt(np.maximum(disc, 0))) * dd[:, 2]  # planar depth of the analytic hit
    inner = (disc > 0.05).reshape(r.height, r.width) & hit
    gap = gt.depth_left[inner] - t_sphere.reshape(r.height, r.width)[inner]
    assert gap.min() > -1e-5  # the mesh is inscribed: never nearer than the sphere
    assert gap.max() < 0.015


def test_glass_first_surface_vs_behind():
    r = rig(width=64, height=48, f=50.0, baseline=0.1)
    cup = Shape(
        "revolve",
        {
            "profile": [
                [0, 0],
                [0.3, 0],
                [0.3, 0],
                [0.3, 0.6],
                [0.3, 0.6],
                [0.27, 0.6],
                [0.27, 0.6],
                [0.27, 0.05],
                [0.27, 0.05],
                [0, 0.05],
            ],
            "segments": 48,
        },
    )
    rot = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # cup axis along -y (camera up)
    scene = make_scene([big_quad(5.0), (cup, "glass", trs((0, 0.3, 2.5), rot))], r=r)
    gt = compute_ground_truth(scene)
    glass = gt.class_left == 3
    assert glass.sum() > 100
    differ = gt.disp_left != gt.disp_left_behind
    assert np.array_equal(differ, glass)  # exactly where glass is
    expected_behind = r.fx * r.baseline / 5.0
    assert np.abs(gt.disp_left_behind[glass] - expected_behind).max() <= TOL_PX
    assert (gt.disp_left[glass] > gt.disp_left_behind[glass]).all()
    # The cup's front wall is nearer than its axis: first-surface depth < 2.5 + 0.3 at its centre column.
    assert gt.depth_left[24, 32] < 2.5


def test_occlusion_band_closed_form():
    r = rig(width=80, height=40, f=40.0, baseline=0.3)
    # Occluder: a quad spanning x in [-0.2, 0.2] at Z = 2 in front of a plane at Z = 4. From the right camera
    # (x = B), plane points with X in [-0.4 - B, 0.4 - B] are hidden; from the left, X in [-0.4, 0.4].
    occluder = (Shape("quad", {"size": [0.4, 10.0]}), "matte", facing_camera(2.0))
    gt = compute_ground_truth(make_scene([big_quad(4.0), occluder], r=r))
    jj = np.arange(r.width) + 0.5
    x_plane = (jj - r.cx) / r.fx * 4.0
    x_quad = (jj - r.cx) / r.fx * 2.0
    on_quad = np.abs(x_quad) <= 0.2
    b = r.baseline
    hidden_right = (x_plane >= -0.4 - b) & (x_plane <= 0.4 - b) & ~on_quad
    # Out of the right image: the point projects left of x = 0.
    x_right = r.fx * (np.where(on_quad, x_quad, x_plane) - b) / np.where(on_quad, 2.0, 4.0) + r.cx
    expected = ~hidden_right & (x_right >= 0)
    margin = (np.abs(x_plane + 0.4 + b) > 1e-3) & (np.abs(x_plane - 0.4 + b) > 1e-3) & (np.abs(np.abs(x_quad) - 0.2) > 1e-3)
    row = gt.occ_left[20]
    assert np.array_equal((row == 255)[margin], expected[margin])
    assert (~expected).sum() >= 4


def test_left_right_consistency_on_visible_pixels():
    r = rig(width=64, height=48, f=50.0, baseline=0.15)
    scene = make_scene([big_quad(4.0), (Shape("sphere", {"radius": 0.5}), "matte", trs((0, 0, 2.5)))], r=r)
    gt = compute_ground_truth(scene)
    from clearstereo.dataset.check import _interior, sample_right_at

    vis = _interior(gt.occ_left == 255, gt.disp_left)
    at, ok = sample_right_at(gt.disp_right, gt.disp_left)
    flat = vis & ok & (gt.instance_left == 1)  # on the plane the disparity is constant: exact agreement
    assert np.abs(at - gt.disp_left)[flat].max() < 1e-4
    assert (np.abs(at - gt.disp_left)[vis & ok] < 1.0).mean() > 0.97


def test_tabletop_glass_always_has_a_behind_label():
    """Glass stands just above the table: no coplanar faces, so every ray through glass finds what is behind."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(
        SceneConfig,
        {**preset("tabletop"), "width": 160, "height": 90, "objects": {"count": [6, 6], "families": {"glassware": 1.0, "pane": 0.3}}},
    )
    holes, glass = 0, 0
    for i in range(4):
        gt = compute_ground_truth(scene_rand(sample_seed(0, i), cfg))
        g = gt.class_left == 3
        glass += g.sum()
        holes += (g & (gt.disp_left_behind == 0)).sum()
    assert glass > 500
    assert holes / glass < 1e-3, (holes, glass)
