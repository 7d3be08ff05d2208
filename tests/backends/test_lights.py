"""Lights (point, spot, sun with its sky, colour temperature) and scattering media, in both backends against
closed forms and each other."""

import numpy as np
import pytest
from conftest import facing_camera, make_scene, rig, tumbler

from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.materials.spec import Material, Medium, Texture, material_class
from clearstereo.render.backends import make_backend
from clearstereo.render.backends.environment import environment_image
from clearstereo.scenes.description.scene import Environment, Light, SceneObject, Shape, look_at, trs
from clearstereo.scenes.samplers.lights import blackbody_rgb

ALBEDO = 0.6
PLANE_Z = 2.0


def _lit_plane(light: Light):
    """A grey Lambertian plane facing the camera at z = 2 (normal -z), black surroundings, one light."""
    mats = {"grey": Material(kind="diffuse", color=(ALBEDO, ALBEDO, ALBEDO))}
    scene = make_scene(
        [(Shape("quad", {"size": [8.0, 8.0]}), "grey", facing_camera(PLANE_Z))], materials=mats, r=rig(width=48, height=36, f=40.0)
    )
    scene.environment = Environment(kind="constant", color=(0.0, 0.0, 0.0))
    scene.lights = [light]
    return scene


def _expected(scene, light: Light) -> np.ndarray:
    """Radiance of the plane at each pixel centre: albedo / pi times the irradiance the light gives there."""
    o, d = scene.rig.pixel_rays("left")
    p = o + d * PLANE_Z  # camera z = planar depth
    n = np.array([0.0, 0.0, -1.0])
    c = np.asarray(light.color)
    if light.kind == "sun":
        to_light = -np.asarray(light.direction) / np.linalg.norm(light.direction)
        e = max(to_light @ n, 0.0) * np.ones(len(p))
    else:
        v = np.asarray(light.position) - p
        r = np.linalg.norm(v, axis=1)
        e = np.clip((v / r[:, None]) @ n, 0, None) / r**2
        if light.kind == "spot":
            axis = np.asarray(light.direction) / np.linalg.norm(light.direction)
            e = e * ((-v / r[:, None]) @ axis > np.cos(np.deg2rad(light.cone_deg)))
    return (ALBEDO / np.pi * e[:, None] * c).reshape(scene.rig.height, scene.rig.width, 3)


LIGHTS = {
    "point": Light(kind="point", color=(2.0, 1.5, 1.0), position=(0.3, -0.2, 0.5)),
    "spot": Light(kind="spot", color=(3.0, 3.0, 3.0), position=(0.0, 0.0, 0.2), direction=(0.1, 0.05, 1.0), cone_deg=20.0),
    "sun": Light(kind="sun", color=(1.0, 2.0, 3.0), direction=(0.3, 0.2, 1.0)),
}


@pytest.mark.parametrize("kind", list(LIGHTS))
def test_delta_lights_match_the_closed_form_in_mitsuba(kind):
    light = LIGHTS[kind]
    scene = _lit_plane(light)
    img = make_backend("mitsuba", spp=16).render(scene, scene.world_meshes(), seed=0)["left"]
    ref = _expected(scene, light)
    edge = np.zeros(ref.shape[:2], bool)
    if kind == "spot":  # pixels the cone's edge crosses are partly lit
        lit = ref[..., 0] > 0
        for shift, axis in ((1, 0), (-1, 0), (1, 1), (-1, 1)):
            edge |= lit != np.roll(lit, shift, axis)
        assert 200 < lit.sum() < 0.8 * lit.size  # the cone really cuts the plane
    err = np.abs(img - ref)[~edge]
    assert err.max() < 0.02 * ref.max()  # direct light of a delta source: no noise beyond pixel integration


@pytest.mark.parametrize("kind", list(LIGHTS))
def test_delta_lights_agree_between_mitsuba_and_cycles(kind):
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    scene = _lit_plane(LIGHTS[kind])
    meshes = scene.world_meshes()
    mi = make_backend("mitsuba", spp=16).render(scene, meshes, seed=0)["left"]
    bl = make_backend("blender", spp=16).render(scene, meshes, seed=0)["left"]
    # Cycles samples its lamps with the same closed form: equal up to float and pixel-filter noise
    assert np.abs(mi.mean((0, 1)) - bl.mean((0, 1))).max() < 0.01 * mi.mean()
    assert np.percentile(np.abs(mi - bl), 95) < 0.03 * mi.max()


def test_colour_temperature_is_a_black_body_of_unit_luminance():
    for k in (2700.0, 4000.0, 6504.0, 9000.0):
        r, g, b = blackbody_rgb(k)
        assert 0.2126 * r + 0.7152 * g + 0.0722 * b == pytest.approx(1.0)
    assert np.allclose(blackbody_rgb(6504.0), 1.0, atol=0.05)  # D65's temperature is the sRGB white
    warm, cool = blackbody_rgb(2700.0), blackbody_rgb(9000.0)
    assert warm[0] > warm[1] > warm[2] and cool[2] > cool[1] > cool[0]


def test_sky_is_brightest_around_the_sun_and_agrees_across_backends():
    to_sun = np.array([0.5, 0.3, 0.6]) / np.linalg.norm([0.5, 0.3, 0.6])
    env = Environment(kind="sky", intensity=1.0, sun_direction=tuple(to_sun), glow=4.0)
    img = environment_image(env)
    h, w = img.shape[:2]
    # Blender's lat-long convention: row from elevation, column u = 0.5 - azimuth / 2 pi
    row = int((np.pi / 2 - np.arcsin(to_sun[2])) / np.pi * h)
    col = int((0.5 - np.arctan2(to_sun[1], to_sun[0]) / (2 * np.pi)) % 1.0 * w)
    lum = img.sum(-1)
    assert lum[row, col] > 0.9 * lum[: h // 2].max() and lum[row, col] > 3 * lum[row, (col + w // 2) % w]
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    # seen by a camera looking towards the sun's side of the sky: both backends show the same sky
    r = rig(width=48, height=36, f=30.0, pose=look_at((0, 0, 0), tuple(to_sun * [1, 1, 0.3])))
    scene = make_scene([], r=r, env=env)
    mi = make_backend("mitsuba", spp=8).render(scene, [], seed=0)["left"]
    bl = make_backend("blender", spp=8).render(scene, [], seed=0)["left"]
    assert np.abs(mi - bl).mean() < 0.02 * mi.mean()


def test_scattering_media_take_the_booster_rule_and_stop_the_behind_label():
    milk = Material(kind="dielectric", ior=1.35, medium=Medium(density=2000.0))
    cloudy = Material(kind="dielectric", ior=1.33, medium=Medium(density=30.0))
    assert material_class(milk) == 1 and not milk.transparent  # 1 cm lets exp(-20) through: opaque
    assert material_class(cloudy) == 3 and cloudy.transparent  # 1 cm lets 74 % through
    with pytest.raises(ValueError, match="only a dielectric"):
        Material(kind="diffuse", medium=Medium())
    scene, r = _milk_glass(2000.0, look_at((0.0, 0.0, 0.6), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0)))
    gt = compute_ground_truth(scene)
    c = r.height // 2
    # from straight above: first the milk's free surface, and behind it... the milk itself (opaque)
    assert np.allclose(gt.depth_left_behind[c, c], 0.6 - 0.06 - 5e-4, atol=1e-6)
    assert gt.class_left[c, c] == 1


def _milk_glass(density, pose):
    md = Medium(albedo=(0.99, 0.97, 0.9), density=density, anisotropy=0.2)
    r = rig(width=48, height=48, f=60.0, baseline=0.05, pose=pose)
    vessel, wetted, surface = tumbler(0.06)
    tex = Material(kind="diffuse", texture=Texture(kind="checker", scale=8, colors=((0.1, 0.1, 0.1), (0.8, 0.7, 0.5))))
    mats = {
        "table": tex,
        "glass": Material(kind="dielectric", ior=1.5),
        "milk": Material(kind="dielectric", ior=1.33, medium=md),
        "milk_in_glass": Material(kind="dielectric", ior=1.33, ext_ior=1.5, medium=md),
        "light": Material(kind="emitter", color=(8.0, 8.0, 8.0)),
    }
    scene = make_scene(
        [
            (Shape("quad", {"size": [2.0, 2.0]}), "table", trs((0, 0, 0))),
            (Shape("revolve", {"profile": vessel, "segments": 48, "outward": "right"}), "glass", trs((0, 0, 5e-4))),
            (Shape("revolve", {"profile": wetted, "segments": 48, "outward": "right"}), "milk_in_glass", trs((0, 0, 5e-4))),
            (Shape("revolve", {"profile": surface, "segments": 48, "outward": "right"}), "milk", trs((0, 0, 5e-4))),
            (Shape("quad", {"size": [0.3, 0.3]}), "light", np.asarray(look_at((0.2, -0.2, 0.5), (0, 0, 0.0)))),
        ],
        materials=mats,
        r=r,
        env=Environment(kind="gradient", intensity=0.5),
    )
    return scene, r


@pytest.mark.parametrize("density", [30.0, 2000.0])
def test_liquid_medium_inside_glass_renders_alike_in_both_backends(density):
    """Seen from above, rays enter the liquid by its free surface and leave by its glass-side face: Cycles
    must leave the medium there too (one object per medium, see blender._volume_object)."""
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    scene, _ = _milk_glass(density, look_at((0.0, -0.12, 0.3), (0.0, 0.0, 0.04)))
    meshes = scene.world_meshes()
    gt = compute_ground_truth(scene)
    liquid = np.isin(gt.instance_left, [3, 4])  # instances count from 1: the liquid's two faces
    assert liquid.sum() > 40
    a = make_backend("mitsuba", spp=256).render(scene, meshes, seed=0)["left"]
    b = make_backend("mitsuba", spp=256).render(scene, meshes, seed=9)["left"]
    bl = make_backend("blender", spp=256).render(scene, meshes, seed=0)["left"]
    noise = np.abs(a[liquid].mean(0) - b[liquid].mean(0)).max()
    # cloudy: within the noise; milk (a hundred scattering events a path): within 6 %, the documented tolerance
    tolerance = 0.01 if density < 100 else 0.06
    assert np.abs(a[liquid].mean(0) - bl[liquid].mean(0)).max() < 3 * noise + tolerance * a[liquid].mean()


def test_coloured_glass_darkens_with_thickness_by_beer_lambert_in_both_backends():
    """Two slabs of one coloured glass, 4 and 8 mm thick, in front of a lamp: the thick one passes exp(-sigma t)
    of what the thin one passes, channel by channel (the interfaces' Fresnel losses are the same and cancel), in
    Mitsuba and in Cycles."""
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    sigma, t = np.array([400.0, 80.0, 350.0]), 0.004
    mats = {
        "green": Material(kind="dielectric", ior=1.5, medium=Medium(albedo=(0.0, 0.0, 0.0), density=tuple(sigma))),
        "lamp": Material(kind="emitter", color=(1.0, 1.0, 1.0)),
    }
    scene = make_scene(
        [
            (Shape("quad", {"size": [4.0, 4.0]}), "lamp", facing_camera(2.0)),
            (Shape("box", {"size": [0.2, 0.3, t]}), "green", trs((-0.12, 0.0, 1.0))),
            (Shape("box", {"size": [0.2, 0.3, 2 * t]}), "green", trs((0.12, 0.0, 1.0))),
        ],
        materials=mats,
        r=rig(width=32, height=24, f=40.0),
    )
    scene.environment = Environment(kind="constant", color=(0.0, 0.0, 0.0))
    gt = compute_ground_truth(scene)
    thin, thick = _interior_of(gt.instance_left == 2), _interior_of(gt.instance_left == 3)
    assert thin.sum() > 20 and thick.sum() > 20 and (gt.class_left[thin] == 3).all()
    expected = np.exp(-sigma * t)
    for backend in ("mitsuba", "blender"):
        img = make_backend(backend, spp=128).render(scene, scene.world_meshes(), seed=0)["left"]
        ratio = img[thick].mean(0) / img[thin].mean(0)
        assert np.abs(ratio - expected).max() < 0.03 + 0.05 * expected.max(), (backend, ratio, expected)


def _interior_of(mask: np.ndarray) -> np.ndarray:
    """A mask shrunk by two pixels (no edge pixel, where a ray may slip past the slab)."""
    inner = mask.copy()
    for _ in range(2):
        inner[1:-1, 1:-1] &= inner[:-2, 1:-1] & inner[2:, 1:-1] & inner[1:-1, :-2] & inner[1:-1, 2:]
        inner[[0, -1], :] = False
        inner[:, [0, -1]] = False
    return inner


def test_roughness_maps_are_exact_patterns_and_render_alike_in_both_backends():
    from clearstereo.materials.spec import RoughnessMap
    from clearstereo.materials.surface_maps import roughness_image

    for kind in ("brushed", "scratched", "smudged"):
        rm = RoughnessMap(kind=kind, high=0.4, scale=4, seed=3)
        a = roughness_image(0.02, rm)
        assert np.array_equal(a, roughness_image(0.02, rm)) and a.min() >= 0.02 - 1e-7 and a.max() <= 0.4 + 1e-7
        assert (a > 0.2).mean() > 0.005 and (a < 0.1).mean() > 0.05  # both clean and rough parts
    brushed = roughness_image(0.02, RoughnessMap(kind="brushed", high=0.4, scale=4, seed=3))
    assert np.abs(np.diff(brushed, axis=1)).mean() < 0.2 * np.abs(np.diff(brushed, axis=0)).mean()  # streaks along u
    with pytest.raises(ValueError, match="only metals and dielectrics"):
        Material(kind="diffuse", roughness_map=RoughnessMap(kind="smudged"))
    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    steel = Material(
        kind="conductor", color=(0.8, 0.8, 0.8), roughness=0.03, roughness_map=RoughnessMap(kind="brushed", high=0.3, scale=3, seed=1)
    )
    glass = Material(kind="dielectric", ior=1.5, roughness_map=RoughnessMap(kind="smudged", high=0.15, scale=3, seed=2))
    tilt = np.asarray(look_at((0, 0, 2.5), (0.0, -1.0, 2.0)))  # a steel plate turned to mirror the checker
    objects = [
        (Shape("quad", {"size": [3.0, 3.0]}), "steel", tilt),
        (Shape("box", {"size": [0.6, 0.6, 0.05]}), "glass", trs((0.4, 0.0, 1.5))),
    ]
    scene = _before_checker(objects, {"steel": steel, "glass": glass}, rig(width=48, height=36, f=40.0))
    a, bl, noise = _mitsuba_twice_and_cycles(scene)
    assert np.abs(a - bl).mean() < 1.5 * noise and abs(a.mean() - bl.mean()) < 0.03 * a.mean()
    scene.materials["steel"] = Material(kind="conductor", color=(0.8, 0.8, 0.8), roughness=0.03)
    plain = make_backend("mitsuba", spp=64).render(scene, scene.world_meshes(), seed=0)["left"]
    assert np.abs(plain - a).mean() > 1.5 * noise  # the map changes the image


CHECKER = Material(kind="diffuse", texture=Texture(kind="checker", scale=6, colors=((0.1, 0.1, 0.1), (0.8, 0.7, 0.5))))


def _before_checker(objects, materials, r):
    """`objects` in front of a checker wall (facing -y at y = 1.5) that they mirror or refract, under a sky."""
    wall = (
        Shape("quad", {"size": [8.0, 8.0], "uv_scale": 2.0}),
        "checker",
        trs((0, 1.5, 2.5), np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])),
    )
    return make_scene([*objects, wall], materials={**materials, "checker": CHECKER}, r=r, env=Environment(kind="gradient", intensity=1.0))


def _mitsuba_twice_and_cycles(scene, spp=64):
    """Mitsuba's left view, Cycles' and the noise (mean |difference| of two Mitsuba seeds)."""
    meshes = scene.world_meshes()
    a = make_backend("mitsuba", spp=spp).render(scene, meshes, seed=0)["left"]
    b = make_backend("mitsuba", spp=spp).render(scene, meshes, seed=4)["left"]
    bl = make_backend("blender", spp=spp).render(scene, meshes, seed=0)["left"]
    return a, bl, float(np.abs(a - b).mean())


def test_bump_maps_are_unit_normals_with_the_asked_slope():
    from clearstereo.materials.spec import BumpMap
    from clearstereo.materials.surface_maps import BUMP_SLOPE, normal_image

    for kind in ("ripple", "hammered", "orange_peel"):
        bm = BumpMap(kind=kind, strength=0.8, scale=4, seed=1)
        img = normal_image(bm)
        assert np.array_equal(img, normal_image(bm))
        n = img * 2 - 1
        assert np.allclose(np.linalg.norm(n, axis=-1), 1, atol=1e-5) and (n[..., 2] > 0).all()
        slope = np.hypot(n[..., 0], n[..., 1]) / n[..., 2]
        assert slope.mean() == pytest.approx(BUMP_SLOPE * 0.8, rel=1e-4)
    ripple = normal_image(BumpMap(kind="ripple", strength=1.0, scale=4)) * 2 - 1
    assert np.abs(ripple[..., 1]).mean() > 20 * np.abs(ripple[..., 0]).mean()  # ridges along u tilt along v


@pytest.mark.parametrize("kind", ["hammered", "ripple"])
def test_bump_maps_render_alike_in_both_backends(kind):
    """Tangent frames from the UVs agree (Mitsuba's normalmap, Cycles' Normal Map node) at moderate angles;
    at grazing views with steep relief Cycles bends shading normals that would reflect below the surface."""
    from clearstereo.materials.spec import BumpMap

    pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    if kind == "hammered":
        mat, shape = (
            Material(kind="conductor", color=(0.8, 0.8, 0.8), roughness=0.02, bump_map=BumpMap(kind=kind, strength=0.7, scale=3, seed=1)),
            Shape("quad", {"size": [3.0, 3.0]}),
        )
    else:  # a glass pane, closed
        mat, shape = (
            Material(kind="dielectric", ior=1.5, bump_map=BumpMap(kind=kind, strength=0.7, scale=4, seed=2)),
            Shape("box", {"size": [3.0, 3.0, 0.01]}),
        )
    scene = _before_checker(
        [(shape, "m", np.asarray(look_at((0, 0, 2.5), (0.0, -1.0, 1.2))))], {"m": mat}, rig(width=64, height=48, f=50.0)
    )
    a, bl, noise = _mitsuba_twice_and_cycles(scene)
    assert np.abs(a - bl).mean() < 1.3 * noise
    scene.materials["m"] = Material(**{**mat.__dict__, "bump_map": None})
    flat = make_backend("mitsuba", spp=64).render(scene, scene.world_meshes(), seed=0)["left"]
    assert np.abs(flat - a).mean() > 3 * noise  # the relief shows


def test_the_enclosed_media_integrator_gives_volpaths_image_where_milk_is():
    """Milk in a glass under an area light and a sky: our integrator (render.backends.mitsuba_media, the default)
    and Mitsuba's volpath agree within their noise on the liquid and on the whole view, where the same liquid
    without its medium (what `path` would draw) is far off; scenes without media keep Mitsuba's `path`."""
    scene, _ = _milk_glass(2000.0, look_at((0.0, -0.12, 0.3), (0.0, 0.0, 0.04)))
    meshes = scene.world_meshes()
    liquid = np.isin(compute_ground_truth(scene, meshes).instance_left, [3, 4])
    assert liquid.sum() > 40
    ours = make_backend("mitsuba", spp=256)
    vol = make_backend("mitsuba", spp=256, media="volpath")
    assert ours.scene_dict(scene, meshes)["integrator"]["type"] == "clearstereo_enclosed_media"
    assert vol.scene_dict(scene, meshes)["integrator"]["type"] == "volpath"
    a, b = (ours.render(scene, meshes, seed=s)["left"] for s in (0, 1))
    v = vol.render(scene, meshes, seed=0)["left"]
    noise = np.abs(a[liquid].mean(0) - b[liquid].mean(0)).max()
    assert np.abs(a[liquid].mean(0) - v[liquid].mean(0)).max() < 3 * noise + 0.01 * v[liquid].mean()
    assert abs(a.mean() - v.mean()) < 3 * abs(a.mean() - b.mean()) + 0.005 * v.mean()
    for key in ("milk", "milk_in_glass"):  # the same liquid, clear
        m = scene.materials[key]
        scene.materials[key] = Material(kind=m.kind, ior=m.ior, ext_ior=m.ext_ior)
    assert not scene.has_media and ours.scene_dict(scene, meshes)["integrator"]["type"] == "path"
    clear = ours.render(scene, meshes, seed=0)["left"]
    assert np.abs(clear[liquid].mean(0) - v[liquid].mean(0)).max() > 10 * noise + 0.05 * v[liquid].mean()


def _fixture_scene(light: Light, radius: float, card: bool):
    """The lit plane with `light` made the fixture it is in a room (scenes.samplers.fixtures) and, with `card`, a
    thin square card between them that casts a shadow."""
    from clearstereo.scenes.samplers.fixtures import fixture

    scene = _lit_plane(light)
    scene.lights = []
    fixture(light, radius, "lamp", scene.objects, scene.materials)
    if card:
        scene.materials["card"] = Material(kind="diffuse", color=(0.0, 0.0, 0.0))
        scene.objects.append(SceneObject("card", Shape("box", {"size": list(CARD_SIZE)}), "card", trs(CARD_AT)))
    return scene


def _plane_pixels(scene) -> np.ndarray:
    """The plane's pixels 3 or more pixels from anything else (the pixel filter spreads a lamp's radiance)."""
    near = compute_ground_truth(scene).instance_left != 1
    for _ in range(2):
        near = near | np.roll(near, 1, 0) | np.roll(near, -1, 0) | np.roll(near, 1, 1) | np.roll(near, -1, 1)
    return ~near


CARD_AT, CARD_SIZE = (0.1, 0.0, 0.9), (0.2, 0.2, 0.01)


def _soft_shadow_reference(scene, light: Light, radius: float) -> np.ndarray:
    """The plane's radiance at each pixel centre under a sphere of radiance I / (pi r^2) shadowed by the card:
    the irradiance summed over 6,000 equal-area points of the sphere facing the pixel's point, each blocked or not
    by the card (a box: slab test on the segment)."""
    o, d = scene.rig.pixel_rays("left")
    p = o + d * PLANE_Z
    k = np.arange(6000) + 0.5
    z = 1 - 2 * k / len(k)
    phi = np.pi * (1 + 5**0.5) * k
    normal = np.stack([np.sqrt(1 - z**2) * np.cos(phi), np.sqrt(1 - z**2) * np.sin(phi), z], 1)
    s = np.asarray(light.position) + radius * normal
    v = s[None] - p[:, None]  # pixel point -> sphere point
    dist = np.linalg.norm(v, axis=2)
    cos_plane = np.clip(-v[..., 2] / dist, 0, None)  # the plane's normal is -z
    cos_sphere = np.clip(-(v * normal[None]).sum(2) / dist, 0, None)
    lo, hi = np.subtract(CARD_AT, np.divide(CARD_SIZE, 2)), np.add(CARD_AT, np.divide(CARD_SIZE, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        t0, t1 = (lo - p[:, None]) / v, (hi - p[:, None]) / v
    near = np.nan_to_num(np.minimum(t0, t1), nan=-np.inf).max(2)
    far = np.nan_to_num(np.maximum(t0, t1), nan=np.inf).min(2)
    blocked = (near <= far) & (far > 0) & (near < 1)
    area = 4 * np.pi * radius**2 / len(k)
    radiance = np.asarray(light.color) / (np.pi * radius**2)
    e = (cos_plane * cos_sphere * ~blocked / dist**2).sum(1) * area
    return (ALBEDO / np.pi * e[:, None] * radiance).reshape(scene.rig.height, scene.rig.width, 3)


@pytest.mark.parametrize("backend", ["mitsuba", "blender"])
def test_a_lamp_with_a_size_keeps_its_intensity_and_casts_the_penumbra_of_its_size(backend):
    """A bulb of radius 6 cm over the plane, a card between them: the plane's radiance is the sphere's closed form
    (unshadowed: the point light's, I cos / d^2), and across the card's shadow the penumbra a sphere of that
    size casts (hundreds of pixels between a fifth and four fifths lit, where a point light has none), in
    Mitsuba and in Cycles; the bulb itself is a surface the labels see."""
    if backend == "blender":
        pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    light, radius = Light(kind="point", color=(2.0, 1.5, 1.0), position=(0.2, -0.1, 0.5)), 0.06
    scene = _fixture_scene(light, radius, card=True)
    assert (compute_ground_truth(scene).instance_left == 2).sum() > 10  # the bulb, seen and labelled like any surface
    plane = _plane_pixels(scene)
    ref = _soft_shadow_reference(scene, light, radius)
    open_ref = _expected(scene, light)
    penumbra = plane & (ref[..., 1] > 0.2 * open_ref[..., 1]) & (ref[..., 1] < 0.8 * open_ref[..., 1])
    lit = plane & (ref[..., 1] > 0.99 * open_ref[..., 1])
    assert penumbra.sum() > 100 and lit.sum() > 300
    assert np.allclose(ref[lit], open_ref[lit], rtol=0.02)  # a sphere wholly in view lights as its centre's point
    img = make_backend(backend, spp=64).render(scene, scene.world_meshes(), seed=0)["left"]
    # the sphere is 16 x 32 facets: its outline is 1-2 % short of the circle's
    assert abs(img[lit].mean() / ref[lit].mean() - 1) < 0.04
    assert abs(img[penumbra].mean() / ref[penumbra].mean() - 1) < 0.06
    assert np.median(np.abs(img[penumbra] - ref[penumbra])) < 0.1 * open_ref[penumbra].mean()


@pytest.mark.parametrize("backend", ["mitsuba", "blender"])
def test_a_spot_with_a_size_keeps_its_intensity_on_its_axis_and_its_shade_cuts_the_beam(backend):
    """A 4 cm disc in its shade, aimed at the plane: on the axis, the disc's closed form L pi r^2 / (r^2 + d^2)
    (the spot's I / d^2 to 0.1 %); half the beam's intensity about where the spot's cone was; dark beyond it; in
    Mitsuba and in Cycles."""
    if backend == "blender":
        pytest.importorskip("bpy", reason="Blender's Python module is not installed")
    light = Light(kind="spot", color=(3.0, 3.0, 3.0), position=(0.4, 0.0, 0.5), direction=(0.0, 0.0, 1.0), cone_deg=15.0)
    scene = _fixture_scene(light, 0.04, card=False)
    plane = _plane_pixels(scene)
    img = make_backend(backend, spp=64).render(scene, scene.world_meshes(), seed=0)["left"]
    axis = np.array([[light.position[0] * 40.0 / PLANE_Z + 24 - 0.5, 18 - 0.5]])  # the pixel the axis meets
    col, row = int(axis[0, 0]), int(axis[0, 1])
    d = PLANE_Z - light.position[2]
    on_axis = ALBEDO / np.pi * 3.0 / (np.pi * 0.04**2) * np.pi * 0.04**2 / (0.04**2 + d**2)
    assert img[row - 1 : row + 2, col - 1 : col + 2, 1].mean() == pytest.approx(on_axis, rel=0.05)
    o, dirs = scene.rig.pixel_rays("left")
    p = (o + dirs * PLANE_Z).reshape(36, 48, 3)
    off = np.degrees(np.arctan2(np.hypot(p[..., 0] - 0.4, p[..., 1]), d))
    beyond = img[plane & (off > 30), 1]  # outside the beam: only what the shade's black inside sends on
    assert len(beyond) > 100 and beyond.mean() < 0.01 * on_axis and np.percentile(beyond, 99) < 0.1 * on_axis
    ring = plane & (off > 13) & (off < 17)
    assert 0.25 < img[ring, 1].mean() / on_axis < 0.75  # about half lit where the cone was
