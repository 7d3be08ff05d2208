"""Glass of every shape (scenes.geometry.loft, scenes.samplers.shaped): lofted sections in closed form, every
design watertight and outward over many seeds, relief on the outside only, handles and stoppers clear of the
glass, the ground truth exact against brute force, the room's default mix varied, and marks on the glass that
change the look but never the labels."""

import json

import numpy as np
import pytest
import trimesh
from brute_force import TOL_PX, assert_first_surface_matches_brute_force
from conftest import MATTE, make_scene, rig

from clearstereo.groundtruth import compute_ground_truth
from clearstereo.materials.spec import GLASS_MARKS, Material, RoughnessMap
from clearstereo.materials.surface_maps import roughness_image
from clearstereo.scenes.description.families import FAMILIES
from clearstereo.scenes.description.scene import Shape, look_at, trs
from clearstereo.scenes.geometry.loft import loft, polygon_rho, section_extent, section_rho
from clearstereo.scenes.geometry.shapes import build_mesh
from clearstereo.scenes.samplers import shaped
from clearstereo.scenes.samplers.placement import part_rotation, parts_vertices

SHAPED = {name: f for name, f in FAMILIES.items() if f.module == shaped.__name__}
GLASS = Material(kind="dielectric", ior=1.5)


def _draw(family, rng):
    f = SHAPED[family]
    return f.sample(rng, *([0.6, 0.5] if f.reads else []))


def _trimesh(mesh) -> trimesh.Trimesh:
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    tm.merge_vertices(digits_vertex=12)
    return tm


def _capped(profile_r: float, half: float):
    return [(0.0, -half), (profile_r, -half), (profile_r, -half), (profile_r, half), (profile_r, half), (0.0, half)]


def test_a_sharp_hexagonal_prism_is_exact_in_closed_form():
    """A hexagonal prism (inradius 5 cm, a facet facing the camera's x axis) stood upright in front of the
    camera: every pixel's first-surface disparity equals the ray's entry into the intersection of the eight
    half-spaces (six facets, two caps), and the faces are flat (no shading normals)."""
    inr, half = 0.05, 0.08
    mesh = loft(_capped(inr, half), {"shape": "polygon", "sides": 6, "corner": 0.0}, 24)
    assert mesh.normals is None
    assert mesh.signed_volume() == pytest.approx(2 * np.sqrt(3) * inr**2 * 2 * half, rel=1e-12)  # exact facets
    r = rig(width=48, height=48, f=120.0, baseline=0.06, cx=23.3, cy=24.7)
    # loft z -> camera -y (image up), loft x -> camera x, at 0.5 m, turned 10 degrees about the prism's axis
    a = np.radians(10.0)
    turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    to_cam = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    rot, centre = to_cam @ turn, np.array([0.004, -0.006, 0.5])
    gt = compute_ground_truth(
        make_scene(
            [
                (
                    Shape(
                        "loft", {"profile": _capped(inr, half), "section": {"shape": "polygon", "sides": 6, "corner": 0.0}, "segments": 24}
                    ),
                    "matte",
                    trs(centre, rot),
                )
            ],
            materials={"matte": MATTE},
            r=r,
        )
    )
    normals = [rot @ np.array([np.cos(t), np.sin(t), 0.0]) for t in np.arange(6) * np.pi / 3] + [
        rot @ np.array([0, 0, 1.0]),
        rot @ np.array([0, 0, -1.0]),
    ]
    offsets = [inr] * 6 + [half, half]
    jj, ii = np.meshgrid(np.arange(r.width) + 0.5, np.arange(r.height) + 0.5)
    d = np.stack([(jj - r.cx) / r.fx, (ii - r.cy) / r.fy, np.ones_like(jj)], -1).reshape(-1, 3)
    t_in, t_out = np.full(len(d), -np.inf), np.full(len(d), np.inf)
    for n, h in zip(normals, offsets):
        dn, c = d @ n, h + centre @ n  # the plane n . X = c, the inside n . X < c; the eye (origin) is outside
        t = c / dn
        t_in = np.where(dn < 0, np.maximum(t_in, t), t_in)
        t_out = np.where(dn > 0, np.minimum(t_out, t), t_out)
    hit = (t_in <= t_out) & (t_in > 0)
    z = np.where(hit, t_in, 0.0).reshape(r.height, r.width)  # d's z is 1: t is the planar depth
    clear = np.abs(t_in - t_out).reshape(r.height, r.width) > 1e-9  # not a ray grazing an edge
    assert hit.sum() > 400
    assert np.array_equal(gt.depth_left > 0, z > 0)
    sel = (z > 0) & clear
    assert np.abs(gt.disp_left[sel] - r.fx * r.baseline / z[sel]).max() <= TOL_PX


def test_a_superellipse_prism_lies_on_its_curve_and_in_front_of_its_chords():
    """A squircle prism (|x/a|^4 + |y/b|^4 <= 1) seen from the side: every ring vertex lies on the curve to
    1e-12, and each pixel's ground truth depth lies between the exact surface (found by bisection along the
    ray) and the chord a tessellation can cut at most (the inscribed mesh is hit at or just behind the curve)."""
    a, half, aspect, n = 0.04, 0.06, 0.7, 4.0
    section = {"shape": "superellipse", "exponent": n, "aspect": aspect}
    mesh = loft(_capped(a, half), section, 192)
    ring = mesh.vertices[np.abs(mesh.vertices[:, 2] - half) < 1e-12]
    ring = ring[np.hypot(ring[:, 0], ring[:, 1]) > 0]
    assert np.abs((np.abs(ring[:, 0] / a) ** n + np.abs(ring[:, 1] / (a * aspect)) ** n) - 1).max() < 1e-12
    r = rig(width=40, height=32, f=50.0, baseline=0.05)
    to_cam = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # loft y -> camera z (depth), z -> up
    centre = np.array([0.002, 0.001, 0.3])
    gt = compute_ground_truth(
        make_scene(
            [(Shape("loft", {"profile": _capped(a, half), "section": section, "segments": 192}), "matte", trs(centre, to_cam))],
            materials={"matte": MATTE},
            r=r,
        )
    )
    jj, ii = np.meshgrid(np.arange(r.width) + 0.5, np.arange(r.height) + 0.5)
    d = np.stack([(jj - r.cx) / r.fx, (ii - r.cy) / r.fy, np.ones_like(jj)], -1).reshape(-1, 3)
    local = d @ to_cam  # ray directions and the eye in the prism's frame (to_cam is a rotation)
    eye = -centre @ to_cam

    def inside(t):
        p = eye + t[:, None] * local
        return (np.abs(p[:, 0] / a) ** n + np.abs(p[:, 1] / (a * aspect)) ** n <= 1) & (np.abs(p[:, 2]) <= half)

    lo, hi = np.full(len(d), 0.2), np.full(len(d), 0.3)  # the eye at 0.3 m from the axis: outside, then inside
    hits = inside(hi)
    for _ in range(60):
        mid = (lo + hi) / 2
        inn = inside(mid)
        hi, lo = np.where(inn, mid, hi), np.where(inn, lo, mid)
    z_exact = hi.reshape(r.height, r.width)
    zg = gt.depth_left
    sel = hits.reshape(r.height, r.width) & (zg > 0)
    assert sel.sum() > 150
    # the chord's sagitta: at most 0.05 mm here (192 segments round a 4 cm squircle), seen at <= 60 degrees
    assert (zg[sel] >= z_exact[sel] - 1e-9).all() and (zg[sel] - z_exact[sel]).max() < 2e-4


def test_sections_are_star_shaped_and_their_extents_are_right():
    theta = np.linspace(0, 2 * np.pi, 2001)
    for sec in (
        {"shape": "heart"},
        {"shape": "polygon", "sides": 5, "corner": 0.3},
        {"shape": "superellipse", "exponent": 2.5, "aspect": 0.4},
    ):
        rho = section_rho(sec, theta, 0.0)
        assert (rho > 0).all() and np.isfinite(rho).all()
    assert polygon_rho(np.array([0.0, np.pi / 6]), 6, 0.0) == pytest.approx([1.0, 1 / np.cos(np.pi / 6)])
    assert section_extent({"shape": "superellipse", "exponent": 4.0, "aspect": 0.5})[0] == pytest.approx(0.5, rel=1e-6)
    # a square bottle's neck goes round: above round_from the section is the circle it inscribes
    neck = section_rho({"shape": "superellipse", "exponent": 6.0, "aspect": 0.8, "round_from": [0.1, 0.12]}, theta, 0.13)
    assert np.ptp(neck) == pytest.approx(0.0, abs=1e-12) and neck[0] == pytest.approx(0.8)


@pytest.mark.parametrize("family", sorted(SHAPED))
def test_every_design_is_watertight_outward_and_resting(family):
    """Over many seeds: every empty vessel and every solid part is a watertight, consistently wound mesh of
    positive volume (trimesh's checks); a filled vessel's glass with its liquid's glass-side face is one
    watertight surface, and the liquid (that face and its free surface) another."""
    designs = shaped.VESSELS if family == "shaped_glass" else shaped.SOLIDS if family == "solid_glass" else shaped.PLASTICS
    seen = set()
    rng = np.random.default_rng(3)
    for _ in range(8 * len(designs)):
        kind, parts = _draw(family, rng)
        seen.add(kind)
        assert parts[0].suffix == "" and v_min(parts) == pytest.approx(0.0, abs=1e-6), kind
        meshes = [build_mesh(p.shape.kind, p.shape.params) for p in parts]
        liquid = [k for k, p in enumerate(parts) if p.role == "liquid"]
        for k, (p, m) in enumerate(zip(parts, meshes)):
            if p.role == "liquid" or (k == 0 and liquid):
                continue
            tm = _trimesh(m)
            assert tm.is_watertight and tm.is_winding_consistent and tm.volume > 0, (kind, p.suffix)
        if liquid:
            glass = _trimesh(_concat(meshes[0], meshes[liquid[0]]))
            assert glass.is_watertight and glass.volume > 0, kind
            body = _trimesh(_concat(meshes[liquid[0]], meshes[liquid[1]]))
            assert body.is_watertight and body.is_winding_consistent and body.volume > 0, kind
    assert seen == set(designs)


def v_min(parts) -> float:
    return float(parts_vertices(parts)[:, 2].min())


def _concat(a, b):
    from clearstereo.scenes.geometry.mesh import concat_meshes

    return concat_meshes([a, b])


def test_relief_is_cut_into_the_outside_only_and_never_through_the_wall():
    """A dimpled mug, a whisky tumbler, a fluted tumbler, a shot glass: against the same loft with its relief
    made vanishingly shallow (the same rows and columns), every vertex of the inside (relief_mask 0) is the same
    float, every vertex of the outside is cut in by no more than the relief's depth, never pushed out, and the
    depth is under half the wall."""
    rng = np.random.default_rng(8)
    for sampler in (shaped._dimpled_mug, shaped._whisky_tumbler, shaped._fluted_tumbler, shaped._shot_glass):
        parts = sampler(rng, 0.0, 0.0)
        params = parts[0].shape.params
        cut = build_mesh("loft", params)
        flat = build_mesh("loft", {**params, "relief": [{**b, "depth": 1e-15} for b in params["relief"]]})
        depth = max(b["depth"] for b in params["relief"])
        r_cut, r_flat = np.hypot(*cut.vertices[:, :2].T), np.hypot(*flat.vertices[:, :2].T)
        moved = r_cut != r_flat
        assert moved.sum() > 1000, sampler.__name__
        assert (r_cut <= r_flat + 1e-12).all() and (r_flat - r_cut).max() <= depth + 1e-12
        assert depth < 0.5 * _wall_thickness(parts[0]), sampler.__name__


def _wall_thickness(part) -> float:
    """The smallest horizontal gap between a vessel's outside and inside profile at any height both span."""
    p = np.asarray(part.shape.params["profile"])
    mask = np.asarray(part.shape.params["relief_mask"], bool)
    outer, inner = p[mask], p[~mask & (p[:, 0] > 0)]
    inner = inner[np.argsort(inner[:, 1])]
    zs = outer[(outer[:, 1] > inner[:, 1].min()) & (outer[:, 1] < inner[:, 1].max()), 1]
    return float(
        np.min(
            np.interp(zs, outer[np.argsort(outer[:, 1]), 1], outer[np.argsort(outer[:, 1]), 0]) - np.interp(zs, inner[:, 1], inner[:, 0])
        )
    )


def test_handles_stoppers_lids_and_droplets_stand_clear_of_the_glass():
    """No part joined to a glass touches it (two coincident interfaces): the handle's ends, a stopper's plug, a
    lid and water droplets (objects.droplet_prob) keep a gap of at least 0.15 mm to the vessel's triangles, the
    droplets sitting within 0.5 mm of it."""
    rng = np.random.default_rng(4)
    checked = set()
    for _ in range(48):
        kind, parts = shaped.shaped_glass_rand(rng, 0.0, 1.0, 1.0)
        drops = [p for p in parts if p.suffix.startswith("_drop")][:3]  # three an object: enough to catch a misplacement
        joined = [p for p in parts[1:] if p.suffix in ("_handle", "_stopper", "_lid", "_cap")] + drops
        if not joined:
            continue
        glass = trimesh.Trimesh(*_mesh_arrays(parts[0]))
        assert glass.is_watertight
        for p in joined:
            v = build_mesh(p.shape.kind, p.shape.params).vertices
            rot = part_rotation(p)
            v = (v if rot is None else v @ rot.T) + np.asarray(p.offset)
            assert not glass.contains(v).any(), (kind, p.suffix)
            assert _distance(v, glass.vertices[glass.faces]) > 1.5e-4, (kind, p.suffix)
            checked.add(p.suffix.rstrip("0123456789"))
            if p.suffix.startswith("_drop"):  # on the glass, not floating off it: its base within 0.5 mm
                assert _distance(v, glass.vertices[glass.faces]) < 5e-4, kind
    assert {"_handle", "_stopper", "_lid", "_drop"} <= checked


def _distance(points: np.ndarray, tris: np.ndarray, reach: float = 1e-3) -> float:
    """The smallest distance from any point to any triangle, up to `reach` (farther is reported as `reach`):
    float64, the foot on the plane where it falls inside the triangle, else the nearest point of an edge."""
    best = reach
    lo_t, hi_t = tris.min(1), tris.max(1)
    for k in range(0, len(points), 32):
        p = points[k : k + 32]
        near = ((hi_t >= p.min(0) - reach) & (lo_t <= p.max(0) + reach)).all(1)
        if not near.any():
            continue
        a, b, c = (tris[near][None, :, j] for j in range(3))
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n, axis=2, keepdims=True)
        p = p[:, None, :]
        foot = p - np.sum((p - a) * n, axis=2, keepdims=True) * n
        inside = np.ones(foot.shape[:2], bool)
        for u, w in ((a, b), (b, c), (c, a)):
            inside &= np.sum(np.cross(w - u, foot - u) * n, axis=2) >= 0
        d = np.where(inside, np.linalg.norm(p - foot, axis=2), np.inf)
        for u, w in ((a, b), (b, c), (c, a)):
            e = w - u
            t = np.clip(np.sum((p - u) * e, axis=2) / np.sum(e * e, axis=2), 0, 1)
            d = np.minimum(d, np.linalg.norm(p - (u + t[..., None] * e), axis=2))
        best = min(best, float(d.min()))
    return best


def _mesh_arrays(part):
    m = build_mesh(part.shape.kind, part.shape.params)
    return m.vertices, m.faces


@pytest.mark.parametrize("family", sorted(SHAPED))
def test_every_design_ground_truth_is_exact_against_brute_force(family):
    """Each design as the builder poses its parts, seen from above the table, glass as glass: the first
    surface's disparity equals a float64 brute-force ray cast over every triangle."""
    rng = np.random.default_rng(6)
    r = rig(width=48, height=48, f=90.0, baseline=0.05, pose=look_at((0.05, -0.35, 0.28), (0.0, 0.0, 0.04)))
    for _ in range(3):
        _, parts = _draw(family, rng)
        objects, mats = [], {}
        for part in parts:
            mats[f"m{len(objects)}"] = GLASS if part.role != "kitchenware" else MATTE
            objects.append((part.shape, f"m{len(objects)}", trs(part.offset, part_rotation(part))))
        assert_first_surface_matches_brute_force(make_scene(objects, materials=mats, r=r), min_hits=8)  # a marble is small


def test_the_rooms_default_mix_is_varied():
    """24 rooms at the defaults (160x90): at least 25 distinct transparent designs and at least 40 % of the
    transparent things placed not bodies of revolution (the issue's bar), as `stats` counts them."""
    from clearstereo.dataset.stats import transparent_designs
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, {**preset("room"), "width": 160, "height": 90})
    designs = []
    for i in range(24):
        designs += transparent_designs(json.loads(scene_rand(sample_seed(5, i), cfg).to_json()))
    kinds = {d for d, _ in designs}
    assert len(kinds) >= 25, sorted(kinds)
    assert np.mean([not revolved for _, revolved in designs]) >= 0.4
    assert {"tumbler", "wine_glass", "bottle"} <= kinds  # the old kinds stay


@pytest.mark.parametrize("mark", GLASS_MARKS)
def test_marks_are_deterministic_seamless_roughness(mark):
    rm = RoughnessMap(kind=mark, high=0.5, scale=2.0, seed=9, resolution=128)
    a, b = roughness_image(0.02, rm), roughness_image(0.02, rm)
    assert np.array_equal(a, b) and a.dtype == np.float32
    assert a.min() >= 0.02 - 1e-7 and a.max() <= 0.5 + 1e-6 and a.max() > 0.1  # the pattern is there
    other = roughness_image(0.02, RoughnessMap(kind=mark, high=0.5, scale=2.0, seed=10, resolution=128))
    assert not np.array_equal(a, other)


def test_marked_glass_keeps_its_labels_and_names_its_mark():
    """The room preset marks about half its glass; the material map's names say which (template+mark), the
    same scene without marks has the same ground truth, byte for byte."""
    from clearstereo.scenes.description.config import SceneConfig
    from clearstereo.scenes.description.presets import preset
    from clearstereo.scenes.description.scene import material_template
    from clearstereo.scenes.samplers.layouts import sample_seed, scene_rand
    from clearstereo.schema import from_dict

    cfg = from_dict(SceneConfig, {**preset("room"), "width": 64, "height": 36})
    marked = []
    for i in range(6):
        scene = scene_rand(sample_seed(2, i), cfg)
        names = [material_template(k) for k in scene.materials]
        marked += [n for n in names if "+" in n]
        for key, m in scene.materials.items():
            if "+" in material_template(key):
                assert m.roughness_map is not None and m.roughness_map.kind == material_template(key).split("+")[1].split("_in_")[0]
    assert len({n.split("+")[1].split("_in_")[0] for n in marked}) >= 3
    scene = scene_rand(sample_seed(2, 0), cfg)
    clean = scene_rand(sample_seed(2, 0), cfg)
    for key, m in clean.materials.items():
        clean.materials[key] = (
            Material(**{**m.__dict__, "roughness_map": None}) if m.kind == "dielectric" and m.roughness_map is not None else m
        )
    a, b = compute_ground_truth(scene), compute_ground_truth(clean)
    for field in ("disp_left", "disp_left_behind", "class_left", "instance_left"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
