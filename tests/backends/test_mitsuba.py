"""The Mitsuba backend draws the scene the ground truth describes: camera mapping, closed-form shading (its depth:
test_conformance.py)."""

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig

from clearstereo.dataset.check import _interior, photometric_error
from clearstereo.dataset.sample import to_srgb8
from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.materials.spec import Material
from clearstereo.render.backends import make_backend
from clearstereo.scenes.description.scene import Environment, Shape, trs


@pytest.fixture(scope="module")
def backend():
    return make_backend("mitsuba", spp=16)


def test_sensor_rays_match_rig(backend):
    r = rig(width=40, height=30, f=33.0, baseline=0.1, cx=17.2, cy=16.9)
    scene = make_scene([(Shape("quad", {"size": [50.0, 50.0]}), "matte", facing_camera(3.0))], r=r)
    _, ray = backend.pixel_rays(scene, scene.world_meshes(), "left")
    d = np.array(ray.d, dtype=np.float64)
    d = d.reshape(3, -1).T if d.shape[0] == 3 else d  # the vectorised variants give (3, N), scalar (N, 3)
    _, ours = r.pixel_rays("left")
    ours = ours / np.linalg.norm(ours, axis=1, keepdims=True)
    assert np.abs(d - ours).max() < 2e-6


def test_diffuse_plane_under_constant_light_closed_form(backend):
    # A Lambertian plane seeing only a uniform environment of radiance L reflects albedo * L.
    r = rig(width=32, height=24, f=20.0)
    mats = {"matte": Material(kind="diffuse", color=(0.2, 0.5, 0.8))}
    scene = make_scene(
        [(Shape("quad", {"size": [1.5, 1.5]}), "matte", facing_camera(2.0))],
        materials=mats,
        r=r,
        env=Environment(kind="constant", color=(1.0, 1.0, 1.0), intensity=0.9),
    )
    img = backend.render(scene, scene.world_meshes(), seed=0)["left"]
    centre = img[9:15, 13:19].reshape(-1, 3).mean(0)
    assert np.allclose(centre, np.array([0.2, 0.5, 0.8]) * 0.9, rtol=0.02)
    assert np.allclose(img[0, 0], 0.9, rtol=1e-3)  # the background is the environment itself


def test_glass_pane_fresnel_reflectance_at_normal_incidence():
    # A slab of IOR n in front of black: it reflects the environment by 2R/(1+R), R = ((n-1)/(n+1))^2.
    be = make_backend("mitsuba", spp=256)
    r = rig(width=24, height=24, f=60.0)
    mats = {"matte": Material(kind="diffuse", color=(0.0, 0.0, 0.0)), "glass": Material(kind="dielectric", ior=1.5)}
    scene = make_scene(
        [
            (Shape("quad", {"size": [50.0, 50.0]}), "matte", facing_camera(5.0)),
            (Shape("box", {"size": [3.0, 3.0, 0.02]}), "glass", trs((0, 0, 2.0))),
        ],
        materials=mats,
        r=r,
        env=Environment(kind="constant", color=(1.0, 1.0, 1.0), intensity=1.0),
    )
    img = be.render(scene, scene.world_meshes(), seed=1)["left"]
    big_r = (0.5 / 2.5) ** 2
    assert abs(img.mean() - 2 * big_r / (1 + big_r)) < 0.01


def test_photometric_warp_on_rendered_matte_scene(backend):
    r = rig(width=64, height=48, f=50.0, baseline=0.15)
    from clearstereo.materials.spec import Texture

    mats = {
        "matte": Material(kind="diffuse", texture=Texture(kind="noise", scale=16, seed=3, colors=((0.02, 0.02, 0.05), (0.9, 0.8, 0.6))))
    }
    scene = make_scene(
        [
            (Shape("quad", {"size": [6.0, 6.0]}), "matte", facing_camera(4.0)),
            (Shape("sphere", {"radius": 0.5}), "matte", trs((0.2, 0, 2.5))),
        ],
        materials=mats,
        r=r,
    )
    be = make_backend("mitsuba", spp=64)
    images = be.render(scene, scene.world_meshes(), seed=0)
    gt = compute_ground_truth(scene)
    left, right = to_srgb8(images["left"]), to_srgb8(images["right"])
    mask = _interior(gt.occ_left == 255, gt.disp_left) & (gt.class_left == 0)
    err, off = photometric_error(left, right, gt.disp_left, mask)
    assert err < 0.5 * off  # the true disparity aligns the texture; 1 px off does not
    assert err < 0.03


def test_scalar_variant_renders_the_same_scene():
    """The fallback used where no LLVM >= 16 exists gives the same image up to Monte Carlo noise."""
    r = rig(width=24, height=18, f=20.0)
    mats = {"matte": Material(kind="diffuse", color=(0.3, 0.6, 0.2)), "glass": Material(kind="dielectric", ior=1.5)}
    scene = make_scene(
        [
            (Shape("quad", {"size": [3.0, 3.0]}), "matte", facing_camera(3.0)),
            (Shape("sphere", {"radius": 0.4, "rings": 12, "segments": 24}), "glass", trs((0, 0, 2.0))),
        ],
        materials=mats,
        r=r,
    )
    scalar = make_backend("mitsuba", spp=64, variant="scalar_rgb").render(scene, scene.world_meshes(), seed=0)["left"]
    llvm = make_backend("mitsuba", spp=64).render(scene, scene.world_meshes(), seed=0)["left"]
    assert abs(scalar.mean() - llvm.mean()) < 0.02
    assert np.abs(scalar[:4].mean((0, 1)) - llvm[:4].mean((0, 1))).max() < 0.01  # matte rows above the sphere
    # a Python integrator would run once per sample in Python there: scalar keeps Mitsuba's volpath for media
    assert make_backend("mitsuba", variant="scalar_rgb").info()["media"] == "volpath"


def test_denoised_views_are_closer_to_the_reference_and_stay_consistent():
    """OIDN with albedo and normal guides: at 16 spp the denoised left view is nearer a 512-spp reference than
    the raw one, and both views are denoised alike (the left-right warp error does not grow)."""
    pytest.importorskip("pyoidn", reason="pip install pyoidn")
    from clearstereo.dataset.check import _interior, sample_right_at
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    scene = scene_rand(sample_seed(0, 1), from_dict(SceneConfig, {**preset("tabletop"), "width": 120, "height": 68}))
    meshes = scene.world_meshes()
    ref = make_backend("mitsuba", spp=512).render(scene, meshes, seed=9)
    raw = make_backend("mitsuba", spp=16).render(scene, meshes, seed=1)
    den_backend = make_backend("mitsuba", spp=16, denoise=True)
    den = den_backend.render(scene, meshes, seed=1)
    assert den_backend.info()["denoise"] == "oidn"
    err = lambda img: float(np.abs(np.clip(img, 0, 1) - np.clip(ref["left"], 0, 1)).mean())  # noqa: E731
    assert err(den["left"]) < 0.6 * err(raw["left"])
    gt = compute_ground_truth(scene, meshes)
    vis = _interior((gt.occ_left == 255) & (gt.class_left == 0), gt.disp_left)

    def warp(views):
        w, ok = sample_right_at(np.clip(views["right"], 0, 1), gt.disp_left)
        return float(np.median(np.abs(w - np.clip(views["left"], 0, 1)).mean(axis=2)[vis & ok]))

    assert warp(den) <= warp(raw)


def test_denoising_guides_follow_glass_to_the_surface_seen():
    """The guides show what a glass pane shows (the checker behind it), not the pane itself."""
    from clearstereo.materials.spec import Texture

    checker = Material(kind="diffuse", texture=Texture(kind="checker", scale=8, colors=((0.05, 0.05, 0.05), (0.9, 0.9, 0.9))))
    mats = {"checker": checker, "glass": Material(kind="dielectric", ior=1.5)}
    r = rig(width=64, height=48, f=50.0)
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    tilt = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    scene = make_scene(
        [
            (Shape("quad", {"size": [4.0, 4.0]}), "checker", facing_camera(3.0)),
            (Shape("box", {"size": [0.8, 0.8, 0.05]}), "glass", trs((-0.5, 0.0, 2.0), tilt)),  # faces 30 deg off
        ],
        materials=mats,
        r=r,
    )
    be = make_backend("mitsuba", spp=4)
    mscene = be.load(scene, scene.world_meshes())
    import mitsuba as mi

    aux = np.array(mi.render(mscene, sensor=0, spp=8, integrator=be._aux()))
    gt = compute_ground_truth(scene)
    glass = _interior(gt.class_left == 3, gt.disp_left)
    albedo, normal = aux[..., 0], aux[..., 3:6]
    assert glass.sum() > 100
    # through the pane: the checker's two colours (times the pane's two Fresnel transmissions), not one value
    assert albedo[glass].max() > 0.7 and albedo[glass].min() < 0.1
    # and the checker's normal (facing the camera, -z), not the tilted pane's own
    assert np.allclose(normal[glass], [0.0, 0.0, -1.0], atol=1e-3)
    first_hit = np.array(mi.render(mscene, sensor=0, spp=8, integrator=mi.load_dict({"type": "aov", "aovs": "nn:sh_normal"})))
    assert np.abs(first_hit[glass][:, 2]).mean() < 0.95  # what the guides replace: the pane's tilted normal


def test_lights_are_picked_by_what_they_give_the_view_and_the_image_stays_the_same():
    """A wall lit by a lamp in front of it, and a lamp behind it: light samples go mostly to the first
    (render.backends.mitsuba_lights), the floor keeps the second sampled, the image converges to the same
    values and is less noisy than with Mitsuba's uniform picks."""
    from clearstereo.render.backends.mitsuba_lights import FLOOR, weights_from
    from clearstereo.scenes.description.scene import Light

    assert np.allclose(weights_from(np.array([3.0, 0.0])), [1 - FLOOR / 2, FLOOR / 2])
    assert np.allclose(weights_from(np.zeros(3)), 1 / 3)
    r = rig(width=32, height=24, f=30.0)
    scene = make_scene([(Shape("quad", {"size": [8.0, 8.0]}), "matte", facing_camera(3.0))], r=r, env=Environment(intensity=0.0))
    scene.lights = [
        Light("point", color=(4.0, 4.0, 4.0), position=(0.5, 0.0, 1.0)),
        Light("point", color=(4.0, 4.0, 4.0), position=(0, 0, 4.0)),
    ]
    meshes = scene.world_meshes()
    # independent samples: stratified ones would split 4 spp evenly between two lights, which no weighting beats
    ours = make_backend("mitsuba", spp=4, sampler="independent")
    uniform = make_backend("mitsuba", spp=4, light_sampling="uniform", sampler="independent")
    assert [e.sampling_weight() for e in ours.load(scene, meshes).emitters()] == pytest.approx([1 - FLOOR / 2, FLOOR / 2])
    assert [e.sampling_weight() for e in uniform.load(scene, meshes).emitters()] == [1.0, 1.0]
    ref = make_backend("mitsuba", spp=1024, light_sampling="uniform", sampler="independent").render(scene, meshes, seed=9)["left"]
    a, u = ours.render(scene, meshes, seed=0)["left"], uniform.render(scene, meshes, seed=0)["left"]
    assert abs(a.mean() - ref.mean()) < 0.02 * ref.mean()
    assert ((a - ref) ** 2).mean() < 0.5 * ((u - ref) ** 2).mean()
    assert ours.info()["light_sampling"] == "contribution" and uniform.info()["light_sampling"] == "uniform"


def test_samples_are_stratified_where_multijitter_keeps_the_count_and_say_so():
    """Mitsuba's multijitter sampler where its grid (isqrt(spp) columns of whole rows) holds spp and the guides'
    spp, as meta.json records; a count it would round up gets independent samples instead, so the spp recorded
    is the spp rendered. The rule is Mitsuba's own: the sampler keeps exactly the counts it admits."""
    from clearstereo.render.backends.mitsuba import multijitter_keeps

    be = make_backend("mitsuba")
    mi = be.mi
    mi.set_variant(be.variant)
    for n in range(1, 40):
        kept = mi.load_dict({"type": "multijitter", "sample_count": n}).sample_count() == n
        assert multijitter_keeps(n) == kept, n
    assert make_backend("mitsuba", spp=9).info()["sampler"] == "multijitter"
    assert make_backend("mitsuba", spp=8).info()["sampler"] == "multijitter"  # a 2 x 4 grid
    assert make_backend("mitsuba", spp=10).info()["sampler"] == "independent"  # multijitter would render 12
    assert make_backend("mitsuba", spp=9, denoise=True, guide_spp=5).info()["sampler"] == "independent"
    assert make_backend("mitsuba", spp=16, sampler="independent").info()["sampler"] == "independent"
    r = rig(width=32, height=24, f=30.0)
    scene = make_scene([(Shape("quad", {"size": [8.0, 8.0]}), "matte", facing_camera(3.0))], r=r, env=Environment(intensity=1.0))
    be = make_backend("mitsuba", spp=9)
    assert be.scene_dict(scene, scene.world_meshes())["left"]["sampler"] == {"type": "multijitter", "sample_count": 9}
    assert "sampler" not in make_backend("mitsuba", spp=10).scene_dict(scene, scene.world_meshes())["left"]
