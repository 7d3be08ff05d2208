"""The Embree binding (scenes.geometry.embree) answers as embreex does, ray for ray: the same triangle and
the same float32 distance for every first hit, the same occlusion, on rays aimed at shared edges and
vertices (where the order in which faces are met decides between neighbours) and through the thread split.
Ground truth files are byte-identical across the change only if this holds."""

import numpy as np
import pytest
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh as EmbreexMesh

from clearstereo.scenes.geometry.embree import PER_THREAD, Triangles
from clearstereo.scenes.geometry.mesh import TriangleMesh, box


def _scene(rng) -> np.ndarray:
    """A tiled floor (every ray below meets shared edges), boxes standing on it and loose triangles."""
    n = 12
    x, y = np.meshgrid(np.linspace(-1, 1, n + 1), np.linspace(-1, 1, n + 1))
    v = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    i = np.arange(n * n).reshape(n, n) + np.arange(n)[:, None]
    quads = np.stack([i, i + 1, i + n + 2, i + n + 1], -1).reshape(-1, 4)
    floor = TriangleMesh(v, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]))
    boxes = [
        box((0.3, 0.2, 0.25)).transformed(np.array([[1, 0, 0, c[0]], [0, 1, 0, c[1]], [0, 0, 1, 0.125], [0, 0, 0, 1]]))
        for c in rng.uniform(-0.8, 0.8, (4, 2))
    ]
    loose = rng.normal(size=(200, 3, 3)) * 0.1 + rng.uniform(-1, 1, size=(200, 1, 3)) + [0, 0, 0.6]
    return np.concatenate([floor.triangles, *(b.triangles for b in boxes), loose])


def _rays(rng, tri, n):
    """From above towards the vertices, the edges' midpoints and random points of the scene."""
    verts = tri.reshape(-1, 3)
    targets = np.concatenate([verts, 0.5 * (tri[:, 0] + tri[:, 1]), rng.uniform(-1.2, 1.2, (n, 3)) * [1, 1, 0.4]])
    targets = targets[rng.permutation(len(targets))[:n]] if len(targets) > n else targets
    origins = rng.uniform(-0.5, 0.5, (len(targets), 3)) + [0, 0, 2.0]
    origins[::3] = [0.1, -0.2, 2.5]  # a third from one eye: rays that fan out as a camera's do
    return origins, targets - origins


def _embreex(tri, o, d, tfar, query):
    scene = rtcore_scene.EmbreeScene()
    EmbreexMesh(scene, np.ascontiguousarray(tri, np.float32))
    o, d = np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32)
    dists = np.full(len(o), tfar, np.float32)
    if query == "OCCLUDED":
        return scene.run(o, d, dists=dists, query=query) != -1
    out = scene.run(o, d, dists=dists, output=1)
    return np.asarray(out["primID"], np.int64), np.asarray(out["tfar"], np.float32)


@pytest.mark.parametrize("tfar", [np.float32(1e37), 1.8])
def test_first_hits_are_embreex_ones(tfar):
    rng = np.random.default_rng(5)
    tri = _scene(rng)
    o, d = _rays(rng, tri, 2 * PER_THREAD + 1001)  # more than two threads' share: the split is used
    prim, t = Triangles(tri).first_hits(o, d, tfar)
    ref_prim, ref_t = _embreex(tri, o, d, tfar, "INTERSECT")
    assert (prim >= 0).mean() > 0.5 and (prim < 0).any()
    np.testing.assert_array_equal(prim, ref_prim)
    np.testing.assert_array_equal(t, ref_t)  # float32 distances to the bit (tfar itself where nothing is hit)


def test_occlusion_is_embreex_one_with_a_shared_origin():
    rng = np.random.default_rng(6)
    tri = _scene(rng)
    eye = np.array([0.3, 0.1, 2.2])
    d = rng.uniform(-1, 1, (5000, 3)) * [1, 1, 0] + [0, 0, -2.2]
    scene = Triangles(tri)
    blocked = scene.occluded(eye[None], d, 0.999)
    np.testing.assert_array_equal(blocked, _embreex(tri, np.broadcast_to(eye, d.shape), d, 0.999, "OCCLUDED"))
    assert blocked.any() and not blocked.all()
    # the shared origin is the same as one per ray
    np.testing.assert_array_equal(blocked, scene.occluded(np.broadcast_to(eye, d.shape), d, 0.999))
    near = scene.occluded(eye[None], d, 0.5)  # the floor is 2.2 below: only what floats above half the way
    np.testing.assert_array_equal(near, _embreex(tri, np.broadcast_to(eye, d.shape), d, 0.5, "OCCLUDED"))
    assert near.sum() < blocked.sum() and not (near & ~blocked).any()


def test_an_empty_scene_misses_everything():
    prim, t = Triangles(np.zeros((0, 3, 3))).first_hits(np.zeros((3, 3)), np.ones((3, 3)))
    assert (prim == -1).all() and (t == np.float32(1e37)).all()
