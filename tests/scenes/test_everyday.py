"""Everyday things (scenes.samplers.everyday), printed graphics (materials.prints) and texture detail fitted to the view
(scenes.geometry.texel): shapes closed and resting, ground truth exact against brute force for every family, prints
legible and shared between the faces of one object, no texel larger than a pixel."""

import numpy as np
import pytest
from brute_force import assert_first_surface_matches_brute_force
from conftest import MATTE, make_scene, rig

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.spec import Texture
from clearstereo.materials.textures import texture_image
from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.description.scene import look_at, trs
from clearstereo.scenes.geometry.outline import extrude, sweep
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers import everyday
from clearstereo.scenes.samplers.placement import part_rotation, parts_vertices

EVERYDAY = {name: f.sample for name, f in FAMILIES.items() if f.module == everyday.__name__}  # each reads no config


def _closed(mesh) -> bool:
    """Every edge shared by exactly two faces, once in each direction (after merging equal positions)."""
    _, inverse = np.unique(np.round(mesh.vertices, 12), axis=0, return_inverse=True)
    f = inverse.reshape(-1)[mesh.faces]
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    fwd = {tuple(e) for e in edges}
    return len(fwd) == len(edges) and all((b, a) in fwd for a, b in fwd)


def test_extrude_and_sweep_are_closed_outward_solids_of_the_right_volume():
    square = extrude([[0, 0], [0, 1], [1, 1], [1, 0]], 0.2)  # clockwise given: turned round
    assert _closed(square) and square.signed_volume() == pytest.approx(0.2)
    notch = extrude([[0, 0], [1, 0], [1, 1], [0.5, 0.3], [0, 1]], 0.1)  # non-convex
    assert _closed(notch) and notch.signed_volume() == pytest.approx(0.1 * (1 - 0.5 * 0.7))
    t = np.linspace(0, np.pi, 40)
    arc = np.stack([0.1 * np.cos(t), np.zeros_like(t), 0.1 * np.sin(t)], 1)
    tube = sweep(arc.tolist(), 0.01, 64)
    assert _closed(tube)
    assert tube.signed_volume() == pytest.approx(np.pi * 0.01**2 * np.pi * 0.1, rel=0.01)  # Pappus
    n = tube.normals[: 40 * 65].reshape(40, 65, 3)
    centre = arc[:, None, :]
    out = tube.vertices[: 40 * 65].reshape(40, 65, 3) - centre
    assert (np.einsum("ijk,ijk->ij", n, out) > 0).all()  # shading normals point out of the tube
    with pytest.raises(ValueError, match="simple polygon"):
        extrude([[0, 0], [1, 1], [1, 0], [0, 1]], 0.1)  # a bow tie


@pytest.mark.parametrize("family", sorted(EVERYDAY))
def test_every_family_is_closed_rests_on_its_base_and_is_deterministic(family):
    rng = np.random.default_rng(11)
    kinds = set()
    for _ in range(12):
        kind, parts = EVERYDAY[family](rng)
        kinds.add(kind)
        assert parts[0].suffix == ""  # the body first: the object's name is its own
        v = parts_vertices(parts)
        for part in parts:
            mesh = build_mesh(part.shape.kind, part.shape.params)
            if part.shape.params.get("outward") != "right":  # open surfaces (a label band, a vessel's wall) aside
                assert _closed(mesh), (family, kind, part.suffix)
                assert mesh.signed_volume() > 0, (family, kind, part.suffix)
        if family not in ("fruit", "cutlery"):  # they lie on curved or bent undersides: the placement finds the lowest point
            assert v[:, 2].min() == pytest.approx(0.0, abs=1e-6), (family, kind)
        size = v.max(0) - v.min(0)
        assert (size > 0.005).all() and (size < 0.5).all(), (family, kind, size)  # tabletop things, in metres
    again = EVERYDAY[family](np.random.default_rng(11))
    first = EVERYDAY[family](np.random.default_rng(11))
    assert [p.shape for p in again[1]] == [p.shape for p in first[1]]
    if family in ("cutlery", "fruit", "kitchenware", "carton", "tableware"):
        assert len(kinds) >= 2, kinds


@pytest.mark.parametrize("family", sorted(EVERYDAY))
def test_every_family_ground_truth_is_exact_against_brute_force(family):
    """Each sampled object, every part posed as the builder poses it, seen from above the table: the first
    surface's disparity equals a float64 brute-force ray cast over every triangle."""
    rng = np.random.default_rng(5)
    r = rig(width=64, height=64, f=90.0, baseline=0.05, pose=look_at((0.05, -0.4, 0.3), (0.0, 0.0, 0.03)))
    for _ in range(2):
        _, parts = EVERYDAY[family](rng)
        objects, mats = [], {}
        for part in parts:
            mats[f"m{len(objects)}"] = MATTE
            objects.append((part.shape, f"m{len(objects)}", trs(part.offset, part_rotation(part))))
        assert_first_surface_matches_brute_force(make_scene(objects, materials=mats, r=r))


def _outer_radius(profile: np.ndarray, z: float) -> float:
    """The largest radius at which a solid of revolution's profile crosses height z."""
    best = 0.0
    for (r0, z0), (r1, z1) in zip(profile[:-1], profile[1:]):
        if min(z0, z1) <= z <= max(z0, z1) and z1 != z0:
            best = max(best, r0 + (r1 - r0) * (z - z0) / (z1 - z0))
    return best


def test_mug_and_pot_handles_are_fixed_into_their_walls():
    from clearstereo.scenes.samplers.everyday import kitchenware_rand, mug_rand

    rng = np.random.default_rng(2)
    for sampler in (mug_rand, kitchenware_rand):
        for _ in range(6):
            kind, parts = sampler(rng)
            profile = np.asarray(parts[0].shape.params["profile"])
            for handle in parts[1:]:
                path = np.asarray(handle.shape.params["path"])
                for end in (path[0], path[-1]) if kind != "pan" else (path[0],):  # a pan's handle has one fixed end
                    r_end, z_end = np.hypot(end[0], end[1]), end[2]
                    r_wall = _outer_radius(profile, z_end)
                    assert r_end < r_wall, (handle.suffix, r_end, r_wall)  # the end starts inside the wall
                assert np.hypot(path[:, 0], path[:, 1]).max() > r_wall + 0.01  # and the grip stands out of it


def _ink_share(img: np.ndarray) -> float:
    lum = img.mean(axis=-1)
    return float((np.abs(lum - np.median(lum)) > 0.3).mean())


@pytest.mark.parametrize("kind", ["label", "carton", "cover", "spine"])
def test_prints_are_deterministic_carry_their_words_and_differ_by_seed(kind):
    from clearstereo.materials.prints import words

    tex = Texture(kind=kind, colors=((0.01, 0.01, 0.01), (0.85, 0.85, 0.8)), seed=4, resolution=256, aspect=2.0)
    a, b = texture_image(tex), texture_image(tex)
    assert a.shape == (256, 256, 3) and np.array_equal(a, b)
    assert 0.02 < _ink_share(a) < 0.7  # printed matter on paper, neither blank nor a solid block
    other = texture_image(Texture(kind=kind, colors=tex.colors, seed=5, resolution=256, aspect=2.0))
    assert not np.array_equal(a, other)
    fixed = texture_image(
        Texture(kind=kind, colors=tex.colors, seed=5, resolution=256, aspect=2.0, text=words(np.random.default_rng(4), kind))
    )
    assert not np.array_equal(fixed, other)  # the recorded words are the ones drawn
    w = words(np.random.default_rng(0), kind)
    assert all(isinstance(s, str) and s for s in w)


def test_a_book_spine_shares_the_cover_print_and_a_bottle_label_fits_its_band():
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    data = preset("room")
    data["objects"]["families"] = {"book": 1.0, "container": 1.0}
    cfg = from_dict(SceneConfig, {**data, "width": 64, "height": 36})
    books = labels = 0
    for i in range(6):
        scene = scene_rand(sample_seed(2, i), cfg)
        by_name = {o.name: scene.materials[o.material] for o in scene.objects}
        for name, m in by_name.items():
            if name.endswith("_spine"):
                cover = by_name[name.removesuffix("_spine") + "_cover"]
                assert m.texture.kind == "spine" and cover.texture.kind == "cover"
                assert m.texture.text == cover.texture.text and m.texture.colors == cover.texture.colors
                assert m.texture.aspect > 3 * cover.texture.aspect  # a spine is long and thin
                books += 1
            if name.endswith("_label"):
                assert m.texture.kind == "label" and m.texture.text and m.texture.aspect > 1.5  # wraps round a bottle
                labels += 1
    assert books >= 2 and labels >= 1


def _stretch(mesh) -> float:
    """Metres per UV unit along the most stretched direction of any triangle (SVD of d(world)/d(uv))."""
    worst = 0.0
    for tri, uv in zip(mesh.vertices[mesh.faces], mesh.uvs[mesh.faces]):
        d = np.column_stack([uv[1] - uv[0], uv[2] - uv[0]])
        if abs(np.linalg.det(d)) < 1e-12:
            continue
        j = np.column_stack([tri[1] - tri[0], tri[2] - tri[0]]) @ np.linalg.inv(d)
        worst = max(worst, float(np.linalg.svd(j, compute_uv=False)[0]))
    return worst


def test_no_texel_is_larger_than_three_quarters_of_a_rendered_pixel_where_a_surface_is_seen():
    """Room scenes ("auto"): for every textured surface in view, its largest texel (stretch / resolution) is no
    wider than 3/4 of a pixel of the scene's camera at the render width, at the nearest depth the surface is seen
    at (from 0.3 m: the closest camera distance). The textures of a small render are smaller than those fitted
    to 1280 px (the old rule), and the ground truth is the same either way."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, {**preset("room"), "width": 128, "height": 72})
    assert cfg.materials.texel_width == "auto"
    fixed = from_dict(
        SceneConfig, {**preset("room"), "width": 128, "height": 72, "materials": {**preset("room")["materials"], "texel_width": 1280}}
    )
    checked, smaller = 0, 0
    for i in range(4):
        scene, old = scene_rand(sample_seed(8, i), cfg), scene_rand(sample_seed(8, i), fixed)
        gt = compute_ground_truth(scene)
        assert np.array_equal(gt.disp_left, compute_ground_truth(old).disp_left)
        f_texel = scene.rig.fx * 4 / 3
        for k, (obj, mesh) in enumerate(zip(scene.objects, scene.world_meshes())):
            m = scene.materials[obj.material]
            seen = gt.instance_left == k + 1
            if m.texture is None or not seen.any():
                continue
            z = float(gt.depth_left[seen].min())
            texel = _stretch(mesh) / m.texture.resolution
            assert texel <= max(z, 0.3) / f_texel * 1.0001, (i, obj.name, texel, z)
            assert m.texture.resolution <= old.materials[obj.material].texture.resolution
            smaller += m.texture.resolution < old.materials[obj.material].texture.resolution
            checked += 1
    assert checked >= 12 and smaller >= checked // 2, (checked, smaller)


def test_every_template_makes_finite_maps_at_every_fitted_resolution():
    """The view-fitted sizes go down to 128 px: no pattern may run out of octaves there (NaN maps)."""
    import dataclasses

    from clearstereo.materials.library import load_library, material_rand
    from clearstereo.materials.surface_maps import normal_image, roughness_image
    from clearstereo.scenes.geometry.texel import SIZES

    for name, template in load_library().items():
        m = material_rand(np.random.default_rng(1), template)
        for res in (SIZES[0], 256):
            if m.texture is not None and m.texture.kind != "image":
                assert np.isfinite(texture_image(dataclasses.replace(m.texture, resolution=res))).all(), name
            if m.roughness_map is not None:
                assert np.isfinite(roughness_image(m.roughness, dataclasses.replace(m.roughness_map, resolution=res))).all(), name
            if m.bump_map is not None:
                assert np.isfinite(normal_image(dataclasses.replace(m.bump_map, resolution=res))).all(), name
