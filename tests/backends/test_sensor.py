"""A colour camera's sensor (render.sensor): the Bayer mosaic, noise per photosite, demosaicing, chroma smoothing,
JPEG; the camera profiles a scene draws; and the picture measures (render.picture) that compare it with photographs."""

import json

import numpy as np
import pytest
from conftest import make_scene, run_cli

from clearstereo.render import sensor as S
from clearstereo.render.camera import develop
from clearstereo.render.picture import fine_power, noise, noise_sigma, penumbra_width, spectrum_slope


def _ramp(h=24, w=32):
    y, x = np.mgrid[0:h, 0:w].astype(float)
    return np.stack([0.1 + 0.01 * x + 0.004 * y, 0.3 + 0.006 * x - 0.003 * y, 0.5 - 0.005 * x + 0.008 * y], axis=-1)


def test_the_mosaic_keeps_one_channel_a_photosite_rggb():
    rgb = _ramp(4, 6)
    raw = S.mosaic(rgb)
    assert raw[0, 0] == rgb[0, 0, 0] and raw[0, 1] == rgb[0, 1, 1] and raw[1, 0] == rgb[1, 0, 1] and raw[1, 1] == rgb[1, 1, 2]
    assert raw[2, 4] == rgb[2, 4, 0] and raw[3, 5] == rgb[3, 5, 2]


@pytest.mark.parametrize("method", ["bilinear", "malvar"])
def test_demosaicing_keeps_the_recorded_channel_and_rebuilds_a_linear_ramp_exactly(method):
    """Both interpolations are exact on a colour field linear in x and y (away from the mirrored border)."""
    rgb = _ramp()
    out = S.demosaic(S.mosaic(rgb), method)
    ch = S.channel_of_photosites(*rgb.shape[:2])
    assert np.array_equal(np.take_along_axis(out, ch[..., None], -1)[..., 0], S.mosaic(rgb))
    assert np.abs(out[3:-3, 3:-3] - rgb[3:-3, 3:-3]).max() < 1e-12


def test_malvar_rebuilds_a_textured_image_better_than_bilinear():
    """Gradient correction (Malvar, He and Cutler) uses the other channels' detail: on a smooth texture whose
    channels share their structure, as a photograph's do, its error is well below bilinear's."""
    rng = np.random.default_rng(0)
    base = S.gaussian_blur(rng.uniform(0, 1, (64, 64, 1)), 1.2)[..., 0]
    rgb = np.stack([0.8 * base + 0.1, 0.7 * base + 0.2, 0.5 * base + 0.3], axis=-1)
    err = {m: np.sqrt(((S.demosaic(S.mosaic(rgb), m) - rgb)[4:-4, 4:-4] ** 2).mean()) for m in ("bilinear", "malvar")}
    assert err["malvar"] < 0.6 * err["bilinear"], err


def test_photosite_noise_has_the_modelled_variance():
    raw = np.full((300, 400), 0.3)
    a = S.photosite_noise(raw, 0.0004, 0.002, np.random.default_rng(2))
    assert np.array_equal(a, S.photosite_noise(raw, 0.0004, 0.002, np.random.default_rng(2)))
    assert a.std() == pytest.approx(np.sqrt(0.0004 * 0.3 + 0.002**2), rel=0.03)
    dark = S.photosite_noise(np.zeros((300, 400)), 0.0004, 0.002, np.random.default_rng(2))
    assert dark.std() == pytest.approx(0.002, rel=0.03)  # read noise alone


def test_chroma_smoothing_keeps_luma_and_lowers_colour_noise():
    rng = np.random.default_rng(3)
    rgb = 0.4 + 0.05 * rng.standard_normal((64, 64, 3))
    out = S.chroma_denoise(rgb, 1.5)
    from clearstereo.colour import LUMA

    assert np.allclose(out @ LUMA, rgb @ LUMA)
    assert (out[..., 0] - out[..., 1]).std() < 0.3 * (rgb[..., 0] - rgb[..., 1]).std()


def _flat_scene(sensor):
    scene = make_scene([])
    scene.info["camera"] = {"white_balance": "none", "tone": "filmic", "sensor": sensor}
    return scene


TRIPOD = {"shot": 0.0002, "read": 0.0005, "blur_px": 0.0, "vignetting": 0.0, "cfa": "rggb", "demosaic": "malvar", "chroma_denoise_px": 0.0}


def test_through_a_mosaic_colour_noise_is_below_luma_noise_and_per_pixel_noise_is_not():
    """The property photographs show (chroma noise no larger than luma noise, render.picture's measure) holds for
    the mosaic and fails for the per-pixel model at the same photosite noise: the difference is the sensor's."""
    flat = np.full((180, 320, 3), 0.2)
    mosaic, _ = develop(_flat_scene(TRIPOD), {"left": flat, "right": flat}, render_seed=0)
    plain = {k: TRIPOD[k] for k in ("shot", "read", "blur_px", "vignetting")}
    per_pixel, _ = develop(_flat_scene(plain), {"left": flat, "right": flat}, render_seed=0)
    m, p = noise(mosaic["left"]), noise(per_pixel["left"])
    assert m["chroma"] < m["luma"] and p["chroma"] > 1.5 * p["luma"], (m, p)
    assert 0.5 < m["luma"] < 3.0  # a base-gain camera's few levels at mid grey
    again, _ = develop(_flat_scene(TRIPOD), {"left": flat, "right": flat}, render_seed=0)
    assert np.array_equal(again["left"], mosaic["left"]) and not np.array_equal(mosaic["left"], mosaic["right"])


def test_a_jpeg_at_the_drawn_quality_is_deterministic_and_smooths_the_chroma():
    rng = np.random.default_rng(4)
    img = np.clip(120 + 6 * rng.standard_normal((96, 128, 3)), 0, 255).astype(np.uint8)
    a, b = S.jpeg(img, 80), S.jpeg(img, 80)
    assert np.array_equal(a, b) and not np.array_equal(a, img)
    assert noise(a)["chroma"] < 0.7 * noise(img)["chroma"]  # 4:2:0 halves the chroma's resolution
    flat = np.full((90, 160, 3), 0.2)
    views, record = develop(_flat_scene({**TRIPOD, "jpeg_quality": 85}), {"left": flat, "right": flat}, render_seed=0)
    plain, _ = develop(_flat_scene(TRIPOD), {"left": flat, "right": flat}, render_seed=0)
    assert record["sensor"]["jpeg_quality"] == 85 and not np.array_equal(views["left"], plain["left"])


def test_the_noise_measure_reads_a_known_sigma_through_texture_and_the_slope_a_known_spectrum():
    rng = np.random.default_rng(5)
    y, x = np.mgrid[0:256, 0:256]
    texture = 100 + 40 * np.sin(x / 9.0) * np.cos(y / 13.0)  # smooth structure the finest band barely sees
    assert noise_sigma(texture + 2.0 * rng.standard_normal(texture.shape)) == pytest.approx(2.0, rel=0.06)
    # a field whose power falls as f^-2 (amplitude 1/f) and white noise (slope 0)
    f = np.hypot(*np.meshgrid(np.fft.fftfreq(256), np.fft.fftfreq(256), indexing="ij"))
    spectrum = np.where(f > 0, 1.0 / np.maximum(f, 1e-9), 0.0) * np.exp(2j * np.pi * rng.uniform(size=f.shape))
    field = np.real(np.fft.ifft2(spectrum))
    field = 128 + 40 * field / field.std()
    assert spectrum_slope(field) == pytest.approx(-2.0, abs=0.3)
    assert spectrum_slope(rng.standard_normal((256, 256))) == pytest.approx(0.0, abs=0.3)
    # the detail kept against a reference: all of it, smoothed away, noise added
    assert fine_power(field, field) == pytest.approx(1.0)
    assert fine_power(S.gaussian_blur(field[..., None], 1.0)[..., 0], field) < 0.2
    assert fine_power(field + 15.0 * rng.standard_normal(field.shape), field) > 1.5


@pytest.mark.parametrize("width", [1.0, 6.0, 15.0])
def test_the_penumbra_measure_reads_the_width_of_a_shadow_edge(width):
    """A square shadow (umbra darkened 60 %) whose edges ramp linearly over `width` pixels: the measure reads the
    width within 20 %, a hard edge (a pixel) under 2 px, and a blurred copy reads wider."""
    y, x = np.mgrid[0:200, 0:200].astype(float)
    inside = np.minimum.reduce([x - 50, 150 - x, y - 50, 150 - y])  # signed distance to the square's edge
    darkening = 0.6 * np.clip(inside / width + 0.5, 0.0, 1.0)
    support = np.ones(darkening.shape, bool)
    measured = penumbra_width(darkening, support)
    assert measured < 2.0 if width <= 1 else measured == pytest.approx(width, rel=0.2)
    assert penumbra_width(S.gaussian_blur(darkening[..., None], 3.0)[..., 0], support) > measured
    assert penumbra_width(np.zeros_like(darkening), support) is None  # no shadow: nothing to read


def test_camera_profiles_are_drawn_per_scene_by_weight_and_recorded(tmp_path):
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import SchemaError, from_dict

    room = preset("room")
    cfg = from_dict(SceneConfig, {**room, "width": 48, "height": 27})
    tripod = [scene_rand(sample_seed(0, i), cfg).info["camera"]["sensor"] for i in range(4)]
    assert {s["profile"] for s in tripod} == {"tripod"} and all(s["max_gain"] == 1.0 and s["cfa"] == "rggb" for s in tripod)
    both = {**room["camera"], "sensor": {"enabled": True, "profiles": {"tripod": 1.0, "phone_dim": 1.0}}}
    mixed = from_dict(SceneConfig, {**room, "width": 48, "height": 27, "camera": both})
    drawn = [scene_rand(sample_seed(0, i), mixed) for i in range(12)]
    names = [s.info["camera"]["sensor"]["profile"] for s in drawn]
    assert set(names) == {"tripod", "phone_dim"}
    phone = next(s.info["camera"]["sensor"] for s in drawn if s.info["camera"]["sensor"]["profile"] == "phone_dim")
    assert 75 <= phone["jpeg_quality"] <= 92 and 1.0 <= phone["chroma_denoise_px"] <= 2.0
    same = scene_rand(sample_seed(0, 0), cfg)
    assert [o.transform for o in same.objects] == [o.transform for o in drawn[0].objects]  # the profile moves nothing else
    bad = {**room["camera"], "sensor": {"enabled": True, "profiles": {"tripd": 1.0}}}
    with pytest.raises(SchemaError, match="camera.sensor.profiles: 'tripd' is not a camera profile"):
        from_dict(SceneConfig, {**room, "camera": bad})
    r = run_cli("render", "--preset", "tiny", "--num-scenes", 1, "--spp", 2, "--quiet", "--out", tmp_path / "phone",
                "--set", "scene.camera.sensor.enabled=true", "--set", "scene.camera.sensor.profiles={phone_dim: 1}")  # fmt: skip
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "phone" / "scenes" / "000000" / "meta.json").read_text())
    assert meta["sensor"]["profile"] == "phone_dim" and meta["sensor"]["gain"] >= 1.0 and "jpeg_quality" in meta["sensor"]
