"""User folders: HDR environment maps and photo textures, picked per scene, recorded, and seen the same way by
both backends."""

import json

import numpy as np
import pytest
from conftest import rig, run_cli
from PIL import Image

from clearstereo.fileio import read_hdr, write_rgbe
from clearstereo.render.backends import make_backend
from clearstereo.scenes.description.scene import Environment, Scene, look_at

DIRECTIONS = {"+x": (1, 0, 0), "+y": (0, 1, 0), "-x": (-1, 0, 0), "-y": (0, -1, 0)}


def _azimuth_map(path, w=64, h=32):
    """Red encodes the column (u), green is constant: what a camera sees tells which column it looks at."""
    img = np.zeros((h, w, 3))
    img[..., 0] = ((np.arange(w) + 0.5) / w)[None, :]
    img[..., 1] = 0.25
    write_rgbe(path, img)
    return img


def test_radiance_files_round_trip(tmp_path):
    img = np.random.default_rng(0).uniform(0.001, 50.0, (6, 10, 3))
    write_rgbe(tmp_path / "a.hdr", img)
    back = read_hdr(tmp_path / "a.hdr")
    # one shared exponent per pixel: the error is within a mantissa step of the pixel's largest channel
    assert back.shape == img.shape and (np.abs(back - img) <= img.max(axis=2, keepdims=True) / 128).all()


def _seen(backend, env, direction):
    r = rig(width=8, height=8, f=40.0, pose=look_at((0, 0, 0), direction, up=(0, 0, 1)))
    return backend.render(Scene(rig=r, objects=[], materials={}, environment=env), [], seed=0)["left"][..., 0].mean()


@pytest.mark.parametrize("name", ["mitsuba", "blender"])
def test_both_backends_use_blenders_equirectangular_convention_and_rotation(tmp_path, name):
    if name == "blender":
        pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    _azimuth_map(tmp_path / "sky.hdr")
    be = make_backend(name, spp=4)
    env = Environment(kind="envmap", path=str(tmp_path / "sky.hdr"))
    # Blender's convention: the image centre (u = 0.5) looks along +x, u = 0.25 along +y, u = 0.75 along -y
    seen = {k: _seen(be, env, d) for k, d in DIRECTIONS.items()}
    assert seen["+x"] == pytest.approx(0.5, abs=0.03) and seen["+y"] == pytest.approx(0.25, abs=0.03)
    assert seen["-y"] == pytest.approx(0.75, abs=0.03)
    # turned by +90 degrees about z: what was seen along +x is now seen along +y
    turned = Environment(kind="envmap", path=str(tmp_path / "sky.hdr"), rotation_deg=90.0)
    assert _seen(be, turned, DIRECTIONS["+y"]) == pytest.approx(0.5, abs=0.03)


def _folders(tmp_path):
    envs, tex = tmp_path / "hdri", tmp_path / "photos"
    envs.mkdir()
    tex.mkdir()
    rng = np.random.default_rng(1)
    for k in range(3):
        write_rgbe(envs / f"sky{k}.hdr", rng.uniform(0.1, 3.0, (16, 32, 3)))
        Image.fromarray(rng.integers(0, 255, (32, 32, 3), dtype=np.uint8)).save(tex / f"photo{k}.{'png' if k else 'jpg'}")
    return envs, tex


def test_folders_are_used_recorded_and_travel_with_the_dataset(tmp_path):
    envs, tex = _folders(tmp_path)
    # without the camera's sensor: white-noise photos at 64x48 and 4 spp under a sensor at 12x gain leave too little
    # for check's photometric test to align (the room preset with its sensor is checked in test_room.py)
    base = ["render", "--preset", "room", "--num-scenes", 3, "--width", 64, "--height", 48, "--spp", 4, "--seed", 3, "--quiet"]
    base += ["--no-sensor"]
    plain = tmp_path / "plain"
    assert run_cli(*base, "--out", plain).returncode == 0
    out = tmp_path / "ds"
    res = run_cli(
        *base,
        "--out",
        out,
        "--set",
        f"scene.lights.environment_dir={envs}",
        "--set",
        f"scene.materials.texture_dir={tex}",
        "--set",
        "scene.materials.photo_share=0.8",
    )
    assert res.returncode == 0, res.stderr
    photos = 0
    for k in range(3):
        folder = out / "scenes" / f"{k:06d}"
        scene = json.loads((folder / "scene.json").read_text())
        env = scene["environment"]
        assert env["kind"] == "envmap" and env["path"].startswith("../../assets/") and env["path"].endswith(".hdr")
        assert 0 <= env["rotation_deg"] < 360
        photos += sum(m["texture"] is not None and m["texture"]["kind"] == "image" for m in scene["materials"].values())
        assert (folder / env["path"]).resolve().is_file()
        a = np.asarray(Image.open(folder / "left.png"), float)
        b = np.asarray(Image.open(plain / "scenes" / f"{k:06d}" / "left.png"), float)
        assert np.abs(a - b).mean() > 2.0  # the images change
    assert photos >= 3
    assert run_cli("check", out).returncode == 0


@pytest.mark.parametrize(
    "setting, message",
    [
        ("scene.lights.environment_dir={missing}", "scene.lights.environment_dir: '{missing}' is not a folder"),
        ("scene.lights.environment_dir={empty}", "no .exr/.hdr files"),
        ("scene.lights.environment_dir={junk}", "not an OpenEXR or Radiance .hdr file"),
        ("scene.materials.texture_dir={empty}", "no .png/.jpg/.jpeg files"),
        ("scene.materials.texture_dir={junk}", "not a readable image"),
    ],
)
def test_bad_folders_are_one_line_exit_2(tmp_path, setting, message):
    (tmp_path / "empty").mkdir()
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "sky.hdr").write_text("not a map")
    (tmp_path / "junk" / "wood.png").write_text("not an image")
    fill = {k: str(tmp_path / k) for k in ("missing", "empty", "junk")}
    res = run_cli("render", "--preset", "room", "--num-scenes", 1, "--out", tmp_path / "o", "--quiet", "--set", setting.format(**fill))
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and message.format(**fill) in lines[0], res.stderr
    assert not (tmp_path / "o").exists()
