"""What every registered backend owes, held for each of render.backends.BACKENDS alike (a third backend is held
here the day it is registered): a handler for every material kind, the defaults it takes from each preset, the
options it added since older manifests, and its own depth equal to the ray-cast ground truth."""

import dataclasses

import numpy as np
import pytest
from conftest import facing_camera, loft_scene, make_scene, rig

from clearstereo.dataset.check import _interior
from clearstereo.groundtruth.compute import compute_ground_truth
from clearstereo.materials.spec import MATERIAL_KINDS
from clearstereo.render.backends import BACKENDS, make_backend, preset_defaults, resolved
from clearstereo.scenes.description.scene import Shape, trs

PRESETS_WITH_DEFAULTS = sorted({p for cls, _ in BACKENDS.values() for p in cls.PRESET_DEFAULTS})


def cross_check_scene():
    rot = np.array([[0.8, -0.6, 0], [0.6, 0.8, 0], [0, 0, 1]])
    return make_scene(
        [
            (Shape("quad", {"size": [50.0, 50.0]}), "matte", facing_camera(6.0)),
            (Shape("sphere", {"radius": 0.7}), "glass", trs((0.2, 0.1, 3.0))),
            (Shape("box", {"size": [0.5, 0.8, 0.4]}), "matte", trs((-1.013, -0.291, 4.0), rot)),
        ],
        r=rig(width=64, height=48, f=50.0, baseline=0.2, cx=30.5, cy=25.0),
    )


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_a_handler_for_every_material_kind_and_the_preset_defaults(name):
    options, cls = BACKENDS[name]
    assert set(cls.kinds()) == set(MATERIAL_KINDS)
    fields = {f.name for f in dataclasses.fields(options)}
    assert all(set(d) <= fields for d in options.PRESET_DEFAULTS.values())
    for preset in PRESETS_WITH_DEFAULTS:  # a preset that brings defaults to one backend brings them to all
        assert preset in options.PRESET_DEFAULTS, f"preset {preset!r} brings no render defaults to backend {name!r}"
        d = resolved(preset_defaults(preset, name), name)
        assert d["spp"] >= 1 and d.get("denoise") in (None, True, False), d
    assert preset_defaults("tabletop", name) == {"spp": next(f.default for f in dataclasses.fields(options) if f.name == "spp")}
    assert set(options.BEFORE) <= fields and set(options.PINNED) <= fields


@pytest.fixture(scope="module", params=sorted(BACKENDS))
def backend(request):
    return make_backend(request.param, spp=1)


@pytest.mark.parametrize("which", ["cross", "loft"])
@pytest.mark.parametrize("view", ["left", "right"])
def test_its_depth_equals_the_ground_truth(backend, which, view):
    """The camera mapping (focal, principal point, half-pixel convention) and the meshes, round and lofted glass."""
    scene = cross_check_scene() if which == "cross" else loft_scene()
    gt = compute_ground_truth(scene)
    z = backend.depth_pass(scene, scene.world_meshes(), view)
    ref = gt.depth_left if view == "left" else gt.depth_right
    inner = _interior(ref > 0, ref, max_step=0.05 if which == "cross" else 0.02)  # off silhouettes
    assert inner.sum() > 1500 and (gt.class_left == 3).sum() > 300
    rel = np.abs(z - ref)[inner] / ref[inner]
    # Float32 intersectors need not be watertight (Mitsuba's lets a ray through a shared edge on 1-2 pixels):
    # those misses are the only disagreements allowed, and they are misses, never offsets.
    bad = rel >= 1e-4
    assert bad.sum() <= 3 and (z[inner][bad] > ref[inner][bad]).all()
