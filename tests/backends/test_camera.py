"""The camera between the renderer and the 8-bit image (render.camera): white balance, exposure, tone curve and
the optional sensor; ground truth never touched."""

import json

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig, run_cli

from clearstereo.materials.spec import Material
from clearstereo.render.camera import AUTO_EXPOSURE_TARGET, apply_sensor, develop, filmic, white_balance_gains
from clearstereo.scenes.description.scene import Light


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


def test_metered_exposure_brings_a_grey_card_to_mid_grey_with_its_ev_offset():
    """A matte card of albedo 0.5 filling the view under a uniform sky of radiance 1 reflects 0.5 (closed form:
    albedo x radiance); metering brings it to 0.18 x 2^EV. The centre counts more than the corners."""
    from clearstereo.render.backends import make_backend
    from clearstereo.render.camera import MID_GREY, metered_luminance
    from clearstereo.scenes.description.scene import Environment, Shape

    card = {"card": Material(kind="diffuse", color=(0.5, 0.5, 0.5))}
    scene = make_scene([(Shape("quad", {"size": [40.0, 40.0]}), "card", facing_camera(2.0))], materials=card, r=rig(32, 24),
                       env=Environment(kind="constant", color=(1.0, 1.0, 1.0), intensity=1.0))  # fmt: skip
    meshes = scene.world_meshes()
    images = make_backend("mitsuba", spp=64).render(scene, meshes, seed=0)
    assert metered_luminance(images["left"]) == pytest.approx(0.5, rel=0.02)
    scene.info.update(exposure="metered", camera={"white_balance": "none", "tone": "srgb", "sensor": None, "exposure_ev": 0.3})
    _, record = develop(scene, images, render_seed=0)
    assert record["exposure"] == pytest.approx(MID_GREY * 2**0.3 / 0.5, rel=0.02) and record["exposure_ev"] == 0.3
    centre = np.zeros((48, 64, 3))
    centre[16:32, 21:43] = 1.0  # a bright patch a ninth of the frame: more than a ninth of the reading
    corner = np.zeros((48, 64, 3))
    corner[:16, :22] = 1.0
    assert metered_luminance(centre) > 1.5 / 9 and metered_luminance(corner) < 0.8 / 9  # a plain mean reads 1/9 for both
    assert metered_luminance(centre) > 2 * metered_luminance(corner)


def test_the_ev_offset_is_drawn_per_scene_from_its_own_stream_and_recorded():
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, {**preset("room"), "width": 48, "height": 27})
    evs = [scene_rand(sample_seed(0, i), cfg).info["camera"]["exposure_ev"] for i in range(6)]
    assert evs == [scene_rand(sample_seed(0, i), cfg).info["camera"]["exposure_ev"] for i in range(6)]  # by seed
    assert len(set(evs)) == 6 and all(-1.5 <= e <= 0.5 for e in evs)
    other = from_dict(
        SceneConfig, {**preset("room"), "width": 48, "height": 27, "camera": {**preset("room")["camera"], "exposure": "auto"}}
    )
    a, b = scene_rand(sample_seed(0, 0), cfg), scene_rand(sample_seed(0, 0), other)
    assert [o.transform for o in a.objects] == [o.transform for o in b.objects] and a.lights == b.lights  # nothing else moved


def test_the_sensor_gain_follows_the_exposure_above_its_base():
    from clearstereo.render.camera import sensor_at

    sensor = {"shot": 0.002, "read": 0.003, "blur_px": 0.0, "vignetting": 0.0, "base_exposure": 2.0}
    assert sensor_at(sensor, 1.0) == {**sensor, "gain": 1.0}  # brighter than the base: the base gain
    dim = sensor_at(sensor, 8.0)
    assert dim["gain"] == 4.0 and dim["shot"] == pytest.approx(0.008) and dim["read"] == pytest.approx(0.012)
    flat = np.full((200, 300, 3), 0.18)
    noisy = apply_sensor(flat, dim, np.random.default_rng(0))
    assert noisy[50:150, 100:200].std() == pytest.approx(np.sqrt(0.008 * 0.18 + 0.012**2), rel=0.05)


def test_room_rooms_are_metered_noisy_and_one_metering_serves_every_lighting_setup(tmp_path):
    """The room defaults: metered, the sensor on, set-ups developed with set-up 0's exposure; the ground truth is
    byte-identical to the old defaults' (auto exposure, no sensor, each set-up metered anew, no key light)."""
    from clearstereo.sample_format import GT_FILES

    common = ["render", "--preset", "room", "--num-scenes", 1, "--width", 48, "--height", 27, "--spp", 2, "--quiet"]
    assert run_cli(*common, "--illuminations", 2, "--out", tmp_path / "new").returncode == 0
    old = ["--set", "scene.camera.exposure=auto", "--no-sensor", "--set", "scene.camera.meter=each_setup", "--set", "scene.lights.key=0"]
    res = run_cli(*common, *old, "--out", tmp_path / "old")
    assert res.returncode == 0, res.stderr
    a, b = tmp_path / "new" / "scenes" / "000000", tmp_path / "old" / "scenes" / "000000"
    for name in GT_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    meta = json.loads((a / "meta.json").read_text())
    scene = json.loads((a / "scene.json").read_text())
    assert meta["exposure_ev"] == scene["info"]["camera"]["exposure_ev"] and meta["sensor"]["gain"] >= 1.0
    setups = json.loads((a / "illuminations.json").read_text())
    assert setups[0]["exposure"] == setups[1]["exposure"] and setups[0]["white_balance"] == setups[1]["white_balance"]
    assert json.loads((b / "meta.json").read_text())["sensor"] is None  # --no-sensor
