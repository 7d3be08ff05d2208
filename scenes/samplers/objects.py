"""Seeded samplers of object shapes, one per family. Sizes are in metres at tabletop scale.

Each `*_rand(rng, ...)` returns a `Shape` whose parameters fully describe the mesh (profiles are stored as
points), so `scene.json` alone rebuilds the exact triangles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from clearstereo.fileio import user_folder_files
from clearstereo.scenes.description.families import one_part
from clearstereo.scenes.description.scene import Shape

TABLE_GAP = 5e-4  # metres: objects rest this far above their support (coplanar faces would z-fight in renderer and labels)
MESH_SUFFIXES = (".obj", ".ply", ".glb", ".gltf", ".stl", ".off")


# The material role of each family the layouts build themselves (the sampled ones say theirs where they
# register): the tabletop's background and the room's structure.
STRUCTURE_ROLES = {
    "background": "background",
    "floor": "floor",
    "wall": "wall",
    "furniture": "furniture",
    "window": "window",
    "glass_door": "screen",  # a glass door or shower screen's pane, and its metal frame
    "frame": "kitchenware",
}


def catmull_rom(z_ctrl, r_ctrl, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A smooth curve r(z) through control points (Catmull-Rom, uniform), sampled at n+1 points."""
    z = np.asarray(z_ctrl, float)
    r = np.asarray(r_ctrl, float)
    p = np.stack([z, r], 1)
    p = np.concatenate([2 * p[:1] - p[1:2], p, 2 * p[-1:] - p[-2:-1]])
    out = []
    segs = len(z) - 1
    for s in range(segs):
        p0, p1, p2, p3 = p[s], p[s + 1], p[s + 2], p[s + 3]
        ts = np.linspace(0, 1, max(2, n // segs) + 1)[:-1] if s < segs - 1 else np.linspace(0, 1, max(2, n // segs) + 1)
        t = ts[:, None]
        out.append(0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2 + (-p0 + 3 * p1 - 3 * p2 + p3) * t**3))
    c = np.concatenate(out)
    return c[:, 0], c[:, 1]


def round_points(points) -> list[list[float]]:
    # Rounded so scene.json stays readable; the rounded values *are* the shape.
    return [[round(float(r), 7), round(float(z), 7)] for r, z in points]


def vessel_profile(z_ctrl, r_ctrl, thickness: float, bottom: float, n: int = 24) -> list[list[float]]:
    """Closed (r, z) profile of an open-topped vessel with walls: outer surface up, rim, inner surface down."""
    z, r = catmull_rom(z_ctrl, r_ctrl, n)
    r = np.maximum(r, 2.5 * thickness)  # the inner wall must keep a positive radius
    outer = list(zip(r, z))
    keep = z >= bottom
    zi = np.concatenate([[bottom], z[keep & (z > bottom)]])
    ri = np.interp(zi, z, r) - thickness
    inner = list(zip(ri[::-1], zi[::-1]))
    top_r = r[-1]
    prof = [(0.0, z[0]), outer[0], *outer, (top_r, z[-1]), (top_r - thickness, z[-1]), *inner, inner[-1], (0.0, bottom)]
    return round_points(prof)


@one_part("glassware", "glass", glass=True)
def glassware_rand(rng: np.random.Generator, kind: str | None = None) -> tuple[str, Shape]:
    kinds = ["cup", "wine_glass", "bottle", "bowl", "vase"]
    kind = kind or kinds[int(rng.integers(len(kinds)))]
    th = rng.uniform(0.0015, 0.0035)
    if kind == "cup":
        h, rb = rng.uniform(0.07, 0.14), rng.uniform(0.025, 0.04)
        rt = rb * rng.uniform(1.0, 1.35)
        prof = vessel_profile([0, h * 0.5, h], [rb, (rb + rt) / 2 * rng.uniform(0.95, 1.08), rt], th, rng.uniform(0.004, 0.01))
    elif kind == "bowl":
        h, rt = rng.uniform(0.04, 0.08), rng.uniform(0.06, 0.1)
        rb = rt * rng.uniform(0.35, 0.5)
        prof = vessel_profile([0, h * 0.35, h], [rb, rt * rng.uniform(0.8, 0.9), rt], th, rng.uniform(0.004, 0.008))
    elif kind == "vase":
        h, rb = rng.uniform(0.15, 0.28), rng.uniform(0.03, 0.05)
        rmax, rneck = rb * rng.uniform(1.2, 1.7), rb * rng.uniform(0.45, 0.7)
        prof = vessel_profile(
            [0, h * 0.35, h * 0.8, h], [rb, rmax, rneck, rneck * rng.uniform(1.1, 1.5)], th, rng.uniform(0.006, 0.012), n=32
        )
    elif kind == "bottle":
        rb, hb = rng.uniform(0.03, 0.045), rng.uniform(0.12, 0.2)
        hs, rn, hn = rng.uniform(0.03, 0.06), rng.uniform(0.011, 0.016), rng.uniform(0.03, 0.07)
        prof = vessel_profile(
            [0, hb * 0.5, hb, hb + hs, hb + hs + hn], [rb, rb, rb * 0.97, rn, rn], min(th, rn / 4), rng.uniform(0.004, 0.01), n=32
        )
    elif kind == "wine_glass":
        rf, tf = rng.uniform(0.03, 0.045), rng.uniform(0.003, 0.005)
        rs, hs = rng.uniform(0.003, 0.006), rng.uniform(0.05, 0.09)
        hb, rbw = rng.uniform(0.06, 0.1), rng.uniform(0.035, 0.05)
        rr = rbw * rng.uniform(0.72, 0.95)
        bowl = vessel_profile([hs, hs + hb * 0.15, hs + hb * 0.5, hs + hb], [rs, rbw * 0.75, rbw, rr], th, hs + rng.uniform(0.003, 0.008))
        # Solid foot and stem below the bowl: replace the bowl's bottom cap with them.
        foot = [[0.0, 0.0], [rf, 0.0], [rf, 0.0], [rf, tf], [rf, tf], [rs * 1.8, tf + 0.004], [rs, tf + 0.012], [rs, hs]]
        prof = round_points([(p[0], p[1]) for p in foot]) + bowl[2:]
    else:
        raise ValueError(f"glassware kind {kind!r}")
    return kind, Shape("revolve", {"profile": prof, "segments": 64})


@one_part("primitive", "clutter", lying_prob=0.3)
def primitive_rand(rng: np.random.Generator) -> tuple[str, Shape]:
    kinds = ["sphere", "box", "cylinder", "torus"]
    kind = kinds[int(rng.integers(len(kinds)))]
    if kind == "sphere":
        return kind, Shape("sphere", {"radius": round(float(rng.uniform(0.02, 0.06)), 6), "rings": 32, "segments": 64})
    if kind == "box":
        return kind, Shape("box", {"size": [round(float(v), 6) for v in rng.uniform(0.03, 0.12, 3)]})
    if kind == "cylinder":
        return kind, Shape(
            "cylinder",
            {"radius": round(float(rng.uniform(0.015, 0.05)), 6), "height": round(float(rng.uniform(0.04, 0.15)), 6), "segments": 64},
        )
    major = float(rng.uniform(0.03, 0.06))
    return kind, Shape(
        "torus", {"major": round(major, 6), "minor": round(float(rng.uniform(0.2, 0.35) * major), 6), "rings": 24, "segments": 48}
    )


@one_part("pane", "glass")
def pane_rand(rng: np.random.Generator) -> tuple[str, Shape]:
    """An upright glass pane or slab: width x thickness x height (y is its thin axis)."""
    w, h = rng.uniform(0.1, 0.25), rng.uniform(0.1, 0.25)
    return "pane", Shape("box", {"size": [round(float(w), 6), round(float(rng.uniform(0.003, 0.015)), 6), round(float(h), 6)]})


@one_part("mirror", "mirror")
def mirror_rand(rng: np.random.Generator) -> tuple[str, Shape]:
    """An upright planar mirror (a thin slab; its faces are all mirror)."""
    w, h = rng.uniform(0.12, 0.3), rng.uniform(0.1, 0.25)
    return "mirror", Shape("box", {"size": [round(float(w), 6), 0.005, round(float(h), 6)]})


def mesh_files(mesh_dir: str) -> list[Path]:
    return user_folder_files(mesh_dir, MESH_SUFFIXES, "objects.mesh_dir")


def check_mesh_files(mesh_dir: str) -> None:
    """The `mesh` family's folder check: every file loads (raises ValueError naming it)."""
    from clearstereo.scenes.geometry.shapes import load_mesh_file

    for f in mesh_files(mesh_dir):
        load_mesh_file(str(f))


@one_part("mesh", "clutter", folder="mesh_dir", check=check_mesh_files)
def mesh_rand(rng: np.random.Generator, mesh_dir: str) -> tuple[str, Shape]:
    files = mesh_files(mesh_dir)
    path = files[int(rng.integers(len(files)))]
    return path.stem, Shape("file", {"path": str(path.resolve()), "size": round(float(rng.uniform(0.06, 0.2)), 6)})


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def lying_flat() -> np.ndarray:
    """Rotation that lays a z-axis shape on its side (cylinders and bottles rolled over)."""
    return np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
