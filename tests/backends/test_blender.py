"""Blender Cycles backend: its depth equals the ray-cast ground truth, its images agree with Mitsuba's."""

import hashlib

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig, run_cli

from clearstereo.dataset.check import _interior
from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.materials.spec import Material, Texture
from clearstereo.sample_format import GT_FILES
from clearstereo.scenes.description.scene import Environment, Shape, look_at, trs

bpy = pytest.importorskip("bpy", reason="Blender's Python module (pip install bpy==5.0.1) is not installed")

from clearstereo.render.backends import make_backend  # noqa: E402


@pytest.fixture(scope="module")
def backend():
    return make_backend("blender", spp=16)


def cross_check_scene():
    r = rig(width=64, height=48, f=50.0, baseline=0.2, cx=30.5, cy=25.0)
    rot = np.array([[0.8, -0.6, 0], [0.6, 0.8, 0], [0, 0, 1]])
    return make_scene(
        [
            (Shape("quad", {"size": [50.0, 50.0]}), "matte", facing_camera(6.0)),
            (Shape("sphere", {"radius": 0.7}), "glass", trs((0.2, 0.1, 3.0))),
            (Shape("box", {"size": [0.5, 0.8, 0.4]}), "matte", trs((-1.013, -0.291, 4.0), rot)),
        ],
        r=r,
    )


@pytest.mark.parametrize("view, hide_glass", [("left", True)])  # the views as they are: test_conformance.py
def test_cycles_depth_equals_ground_truth(backend, view, hide_glass):
    """Proves the camera mapping (focal, principal point, half-pixel convention) and the meshes."""
    scene = cross_check_scene()
    gt = compute_ground_truth(scene)
    z = backend.depth_pass(scene, scene.world_meshes(), view, hide_transparent=hide_glass)
    ref = gt.depth_left_behind if hide_glass else (gt.depth_left if view == "left" else gt.depth_right)
    inner = _interior(ref > 0, ref, max_step=0.05)  # off silhouettes
    assert inner.sum() > 2000
    assert (np.abs(z - ref)[inner] / ref[inner]).max() <= 1e-4
    if hide_glass:
        assert (np.abs(gt.disp_left_behind - gt.disp_left) > 0).sum() > 100  # the glass really was hidden


def test_camera_intrinsics_mapping():
    from clearstereo.render.backends.blender_world import camera_intrinsics

    r = rig(width=200, height=100, f=150.0, cx=90.0, cy=60.0)
    k = camera_intrinsics(r)
    assert k["lens"] / k["sensor_width"] * 200 == pytest.approx(150.0)
    assert k["shift_x"] == pytest.approx(0.05) and k["shift_y"] == pytest.approx(0.05)


def matte_scene():
    r = rig(width=64, height=48, f=50.0, baseline=0.2)
    mats = {
        "tex": Material(kind="diffuse", texture=Texture(kind="checker", scale=4, colors=((0.1, 0.1, 0.1), (0.8, 0.7, 0.5)))),
        "red": Material(kind="diffuse", color=(0.7, 0.2, 0.1)),
        "light": Material(kind="emitter", color=(6.0, 6.0, 6.0)),
    }
    light = np.asarray(look_at((0, -2.0, 0.5), (0, 0, 3.0)))
    return make_scene(
        [
            (Shape("quad", {"size": [6.0, 4.5]}), "tex", facing_camera(4.0)),
            (Shape("sphere", {"radius": 0.5}), "red", trs((0.3, 0.1, 2.5))),
            (Shape("quad", {"size": [1.0, 1.0]}), "light", light),
        ],
        materials=mats,
        r=r,
        env=Environment(kind="gradient", intensity=0.8),
    )


def test_blender_and_mitsuba_images_of_a_matte_scene_agree():
    """Same textures (orientation), lights (one-sided), environment: the difference is under the noise."""
    scene = matte_scene()
    meshes = scene.world_meshes()
    mi_a = make_backend("mitsuba", spp=128).render(scene, meshes, seed=0)
    mi_b = make_backend("mitsuba", spp=128).render(scene, meshes, seed=7)
    bl = make_backend("blender", spp=128).render(scene, meshes, seed=0)
    for view in ("left", "right"):
        noise = np.abs(mi_a[view] - mi_b[view]).mean()  # Mitsuba against itself: the noise level at 128 spp
        diff = np.abs(mi_a[view] - bl[view]).mean()
        assert diff < 1.2 * noise, (view, diff, noise)
        assert abs(mi_a[view].mean() - bl[view].mean()) < 0.02 * mi_a[view].mean()


def test_blender_dataset_passes_check_with_the_same_ground_truth(tiny_dataset, tmp_path):
    out = tmp_path / "bl"
    res = run_cli("render", "--preset", "tiny", "--backend", "blender", "--out", out, "--num-scenes", 2, "--seed", 7, "--spp", 8, "--quiet")
    assert res.returncode == 0, res.stderr[-2000:]
    check = run_cli("check", out)
    assert check.returncode == 0, check.stdout  # includes the photometric warp check
    for name in ("000000", "000001"):
        for f in ("scene.json", *GT_FILES):
            a = hashlib.sha256((out / "scenes" / name / f).read_bytes()).hexdigest()
            b = hashlib.sha256((tiny_dataset / "scenes" / name / f).read_bytes()).hexdigest()
            assert a == b, f"{name}/{f} differs between backends"
    import json

    meta = json.loads((out / "scenes" / "000000" / "meta.json").read_text())
    assert meta["renderer"]["backend"] == "blender" and meta["renderer"]["blender"].startswith("5.")


def test_export_blend_opens_with_both_cameras(tiny_dataset, tmp_path):
    out = tmp_path / "scene.blend"
    res = run_cli("export-blend", tiny_dataset / "scenes" / "000001", out)
    assert res.returncode == 0, res.stderr[-2000:]
    code = (
        "import bpy, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[1]);"
        "print(sorted(o.name for o in bpy.data.objects if o.type == 'CAMERA'), len(bpy.data.materials) > 0,"
        " all(i.packed_file is not None for i in bpy.data.images), bpy.context.scene.cycles.samples)"
    )
    import subprocess
    import sys

    probe = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True)
    assert "['camera_left', 'camera_right'] True True 8" in probe.stdout, probe.stdout + probe.stderr  # the sample's 8 spp
    assert "(Cycles: spp 8, max_depth 32, denoise False, as the sample was rendered)" in res.stdout, res.stdout
    bad = run_cli("export-blend", tmp_path, tmp_path / "x.blend")
    assert bad.returncode == 2 and "no scene.json" in bad.stderr


@pytest.mark.parametrize("roughness, tolerance", [(0.0, 0.01), (0.3, 0.10)])
def test_plastic_agrees_between_backends_within_the_documented_tolerance(roughness, tolerance):
    """Smooth plastic is the same model in both; rough plastic is Mitsuba's principled against Cycles'
    Principled: within 10 % (Mitsuba's roughplastic was 45 % darker here)."""
    mats = {"p": Material(kind="plastic", color=(0.6, 0.6, 0.6), roughness=roughness)}
    r = rig(width=32, height=24, f=30.0, pose=look_at((0, -1.0, 1.0), (0, 0, 0)))
    scene = make_scene([(Shape("quad", {"size": [20.0, 20.0]}), "p", trs())], materials=mats, r=r, env=Environment(kind="gradient"))
    meshes = scene.world_meshes()
    mi = make_backend("mitsuba", spp=128).render(scene, meshes, seed=0)["left"].mean()
    bl = make_backend("blender", spp=128).render(scene, meshes, seed=0)["left"].mean()
    assert abs(bl / mi - 1) < tolerance, (mi, bl)
