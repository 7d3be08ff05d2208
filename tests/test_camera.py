"""The camera between the renderer and the 8-bit image (render.camera): white balance, exposure, tone curve and
the optional sensor; ground truth never touched."""

import json

import numpy as np
import pytest
from conftest import make_scene, run_cli

from clearstereo.render.camera import AUTO_EXPOSURE_TARGET, apply_sensor, develop, filmic, white_balance_gains
from clearstereo.scenes.scene import Light


def _scene(**camera):
    scene = make_scene([])
    scene.info["camera"] = {"white_balance": "none", "tone": "srgb", "sensor": None, **camera}
    return scene


def test_the_filmic_curve_rolls_off_highlights_without_clipping():
    x = np.linspace(0, 16, 2001)
    y = filmic(x)
    assert y[0] == 0 and (np.diff(y) > 0).all() and y[-1] < 1.0
    assert filmic(np.array([AUTO_EXPOSURE_TARGET["filmic"]]))[0] == pytest.approx(0.86, abs=0.01)  # auto exposure's 99th percentile
    assert filmic(np.array([0.18]))[0] > 0.18  # mid grey lifted, as a camera's curve does


def test_grey_world_makes_a_colour_cast_neutral_and_lights_mode_uses_the_lamps():
    rng = np.random.default_rng(0)
    grey = rng.uniform(0.05, 0.6, (48, 64, 1)) * np.ones(3)
    cast = grey * np.array([1.0, 0.62, 0.3])  # a 2700 K-like lamp on grey things
    scene = _scene(white_balance="grey_world")
    gains = white_balance_gains(scene, cast, "grey_world")
    balanced = (cast * gains).reshape(-1, 3).mean(0)
    assert balanced.max() / balanced.min() < 1.01 and gains[1] == 1.0
    lamp = make_scene([])
    lamp.lights = [Light(kind="point", color=(2.0, 1.0, 0.5), position=(0, 0, 1))]
    lamp.environment.intensity = 0.0
    assert white_balance_gains(lamp, cast, "lights") == pytest.approx([0.5, 1.0, 2.0], rel=1e-6)
    views, record = develop(scene, {"left": cast, "right": cast}, render_seed=1)
    mean = views["left"].reshape(-1, 3).astype(float).mean(0)
    assert mean.max() - mean.min() < 3 and record["white_balance"]["mode"] == "grey_world"
    raw, _ = develop(_scene(), {"left": cast, "right": cast}, render_seed=1)
    raw_mean = raw["left"].reshape(-1, 3).astype(float).mean(0)
    assert raw_mean[0] - raw_mean[2] > 40  # without white balance the cast stays


def test_the_sensor_adds_the_modelled_noise_independently_per_view_with_vignetting():
    sensor = {"shot": 0.002, "read": 0.003, "blur_px": 0.5, "vignetting": 0.25}
    flat = np.full((200, 300, 3), 0.25)
    a = apply_sensor(flat, sensor, np.random.default_rng(1))
    b = apply_sensor(flat, sensor, np.random.default_rng(1))
    assert np.array_equal(a, b)  # seeded
    centre = a[80:120, 130:170] - flat[80:120, 130:170] * (1 - 0.25 * 0.0)
    expected = np.sqrt(0.002 * 0.25 + 0.003**2)
    assert centre.std() == pytest.approx(expected, rel=0.1)
    assert a[:10, :10].mean() < 0.25 * (1 - 0.2)  # the corners fall off
    scene = _scene(sensor=sensor)
    views, record = develop(scene, {"left": flat, "right": flat}, render_seed=3)
    dl = views["left"][60:140, 100:200].astype(float)
    dr = views["right"][60:140, 100:200].astype(float)
    corr = np.corrcoef((dl - dl.mean()).ravel(), (dr - dr.mean()).ravel())[0, 1]
    assert abs(corr) < 0.05 and record["sensor"] == sensor  # each view its own noise


def test_a_sensor_changes_the_images_but_not_one_byte_of_ground_truth(tmp_path):
    from clearstereo.sample_format import GT_FILES

    common = ["render", "--preset", "tiny", "--num-scenes", "1", "--spp", "4"]
    clean, noisy = tmp_path / "clean", tmp_path / "noisy"
    assert run_cli(*common, "--out", clean).returncode == 0
    r = run_cli(*common, "--out", noisy, "--set", "scene.camera.sensor.enabled=true", "--set", "scene.camera.white_balance=grey_world")
    assert r.returncode == 0, r.stderr
    a, b = clean / "scenes" / "000000", noisy / "scenes" / "000000"
    for name in GT_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / "left.png").read_bytes() != (b / "left.png").read_bytes()
    meta = json.loads((b / "meta.json").read_text())
    assert set(meta["sensor"]) == {"shot", "read", "blur_px", "vignetting"} and meta["white_balance"]["mode"] == "grey_world"
    assert json.loads((a / "meta.json").read_text())["sensor"] is None
