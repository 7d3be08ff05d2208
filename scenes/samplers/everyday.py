"""Everyday things on a real table, as compound objects (`scenes.description.families.Part` lists, z up, resting on z = 0):
mugs with handles, pots and pans with rims and handles, cutlery, plates and bowls, books, printed cartons and
cans, fruit, a potted plant, folded towels. Each sampler is `*_rand(rng) -> (kind, parts)`, a family of its own
(the mug, the carton and the can may stand between a room's camera and its glass); every shape is one
of `scenes.geometry.mesh`'s builders with its parameters in scene.json, so the ground truth ray-casts the same
triangles the renderers draw.

Parts of one object may overlap each other (a handle reaches into the wall it is fixed to, leaves meet in the
pot): they are opaque, so only their outer surface is ever seen or labelled.
"""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.description.families import Part, family
from clearstereo.scenes.description.scene import Shape
from clearstereo.scenes.samplers.objects import lying_flat, round_points, yaw
from clearstereo.scenes.samplers.vessels import CAP_GAP, SEGMENTS, vessel_parts


def _r(x: float) -> float:
    return round(float(x), 6)


def _rotation(m: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(_r(v) for v in row) for row in np.asarray(m))


def _pitch_up(angle: float) -> np.ndarray:
    """Turns +x up towards +z by `angle` (about -y)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


ON_SIDE = _rotation(_pitch_up(-np.pi / 2))  # a solid of revolution's axis (z) laid along x
UPRIGHT = _rotation(lying_flat())  # an outline extruded along z stood in the xz plane, extruded along y


def _revolve(profile, segments: int = SEGMENTS, outward: str = "right") -> Shape:
    # rounding is idempotent: profiles from vessel_parts (already rounded) keep their exact values
    return Shape("revolve", {"profile": round_points(profile), "segments": segments, "outward": outward})


def _solid(profile, segments: int = SEGMENTS) -> Shape:
    """A closed solid of revolution (profile from the axis at the bottom to the axis at the top)."""
    return Shape("revolve", {"profile": round_points(profile), "segments": segments})


def _sweep(path, radius, sides: int = 16, aspect: float = 1.0) -> Shape:
    radius = _r(radius) if np.isscalar(radius) else [_r(v) for v in radius]
    return Shape("sweep", {"path": [[_r(v) for v in p] for p in path], "radius": radius, "sides": sides, "aspect": _r(aspect)})


def _arc_handle(x_wall: float, z0: float, z1: float, reach: float, into: float, n: int = 20) -> list[list[float]]:
    """A C-shaped handle in the xz plane: from the wall at height z0 out by `reach` and back at z1; its ends
    start `into` inside the wall (fixed to it)."""
    t = np.linspace(0.0, np.pi, n)
    zc, half = (z0 + z1) / 2, (z1 - z0) / 2
    x = x_wall - into + (reach + into) * np.sin(t)
    z = zc - half * np.cos(t) * (1 + 0.15 * np.sin(t))
    return np.stack([x, np.zeros(n), z], 1).tolist()


@family("mug", occluder=True)
def mug_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A ceramic mug: thick walls, a rounded foot, a C handle fixed into the wall."""
    h, rb = float(rng.uniform(0.08, 0.11)), float(rng.uniform(0.035, 0.045))
    rt = rb * float(rng.uniform(1.0, 1.08))
    wall = float(rng.uniform(0.004, 0.006))
    prof = vessel_parts([0, h / 2, h], [rb, (rb + rt) / 2, rt], wall, 0.008, None)[0]
    grip = float(rng.uniform(0.005, 0.007))
    path = _arc_handle(rb, h * 0.22, h * 0.8, float(rng.uniform(0.022, 0.032)), 0.004)
    parts = [Part("", "mug", _revolve(prof), "ceramic"), Part("_handle", "mug", _sweep(path, grip, 16, 0.75), "ceramic", body=0)]
    return "mug", parts


def _pot_profile(r: float, h: float, wall: float, bead: float) -> list[tuple[float, float]]:
    """A pot's wall with a rolled rim: outer wall up, a half-round bead at the top, the inner wall down."""
    a = np.linspace(-np.pi / 2, np.pi / 2, 9)
    bead_pts = [(r + bead * np.cos(t), h - bead + bead * np.sin(t)) for t in a]
    return [
        (0.0, 0.0), (r - 0.004, 0.0), (r - 0.004, 0.0), (r, 0.004), (r, h - 2 * bead),
        *bead_pts, (r - wall, h - bead), (r - wall, wall + 0.002), (r - wall - 0.003, wall), (0.0, wall),
    ]  # fmt: skip


@family("kitchenware")
def kitchenware_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """Metal kitchenware: a pot with a rolled rim and two loop handles, or a pan with a flared wall and a long
    tapered handle (a black grip on some)."""
    if rng.random() < 0.5:
        r, h = float(rng.uniform(0.07, 0.11)), float(rng.uniform(0.08, 0.14))
        prof = _pot_profile(r, h, 0.002, 0.003)
        parts = [Part("", "kitchenware", _revolve(prof, outward="volume"), "kitchenware")]
        reach, z0 = float(rng.uniform(0.02, 0.03)), h * 0.62
        for k, sign in enumerate((1.0, -1.0)):
            path = np.asarray(_arc_handle(r, z0, z0 + 0.025, reach, 0.003, 12))
            path[:, 0] *= sign
            parts.append(Part(f"_handle{k}", "kitchenware", _sweep(path, 0.004, 12), "kitchenware", body=0))
        return "pot", parts
    r, h = float(rng.uniform(0.09, 0.13)), float(rng.uniform(0.03, 0.05))
    prof = [
        (0.0, 0.0),
        (r * 0.8, 0.0),
        (r * 0.8, 0.0),
        (r * 0.84, 0.004),
        (r, h),
        (r, h),
        (r - 0.003, h),
        (r * 0.8 - 0.003, 0.006),
        (0.0, 0.004),
    ]
    length = float(rng.uniform(0.16, 0.22))
    t = np.linspace(0.0, 1.0, 12)
    x0 = r * 0.95 - 0.006  # starts inside the rim: fixed to the wall
    path = np.stack([x0 + length * t, np.zeros_like(t), h * 0.7 + length * 0.18 * t**1.2], 1)
    radius = 0.007 + 0.004 * t
    parts = [Part("", "kitchenware", _revolve(prof, outward="volume"), "kitchenware")]
    grip = rng.random() < 0.5
    parts.append(
        Part("_handle", "kitchenware", _sweep(path, radius, 14, 0.55), "grip" if grip else "kitchenware", body=None if grip else 0)
    )
    return "pan", parts


def _outline(points) -> list[list[float]]:
    return [[_r(x), _r(y)] for x, y in points]


@family("cutlery")
def cutlery_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A fork, knife or spoon lying flat: its outline (handle along +x from x = 0) extruded 2-3 mm, the ends
    bent up a little."""
    kind = ("fork", "knife", "spoon")[int(rng.integers(3))]
    length = float(rng.uniform(0.17, 0.21))
    hl = length * 0.58  # the handle's share
    hw0, hw1 = 0.005, float(rng.uniform(0.009, 0.012))
    top = [(hl * t, hw0 + (hw1 - hw0) * np.sin(np.pi * t / 1.25)) for t in np.linspace(1.0, 0.0, 8)]  # hl -> 0
    bottom = [(x, -y) for x, y in top[::-1]]  # 0 -> hl
    if kind == "knife":
        bw = float(rng.uniform(0.016, 0.022))
        blade = [(hl + (length - hl) * t, -hw0 + bw * (1 - t**3)) for t in np.linspace(1.0, 0.0, 10)[1:]]  # tip -> heel
        outline = [*bottom, (length - 0.002, -hw0), (length, -hw0 + 0.001), *blade, *top]
    elif kind == "fork":
        hw, tine_l, tines = float(rng.uniform(0.011, 0.013)), length * 0.17, 4
        neck, root = hl + length * 0.1, length - tine_l
        gap = 2 * hw / (2 * tines - 1)
        tips = []
        for k in range(tines):
            y0 = -hw + 2 * k * gap
            tips += [(root, y0), (length, y0 + 0.1 * gap), (length, y0 + 0.9 * gap), (root, y0 + gap)]
        outline = [*bottom, (neck, -hw), *tips, (neck, hw), *top]
    else:
        bw, bl = float(rng.uniform(0.017, 0.022)), length * 0.3
        cx = length - bl / 2
        bowl = [(cx + bl / 2 * np.cos(t), bw * np.sin(t)) for t in np.linspace(-0.9 * np.pi, 0.9 * np.pi, 25)]
        outline = [*bottom, *bowl, *top]
    thickness = float(rng.uniform(0.002, 0.003))
    shape = Shape("extrude", {"outline": _outline(outline), "thickness": _r(thickness), "bend": _r(rng.uniform(0.003, 0.008))})
    return kind, [Part("", "cutlery", shape, "kitchenware")]


@family("tableware")
def tableware_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A ceramic plate (a well and a raised rim, solid) or a bowl (a foot ring and thin walls)."""
    if rng.random() < 0.55:
        r, t = float(rng.uniform(0.09, 0.14)), float(rng.uniform(0.004, 0.006))
        well, rim_h = r * float(rng.uniform(0.55, 0.7)), float(rng.uniform(0.012, 0.02))
        prof = [
            (0.0, 0.0), (well * 0.7, 0.0), (well * 0.7, 0.0), (well * 0.72, 0.003), (well, 0.003), (r, rim_h),
            (r, rim_h), (r - 0.003, rim_h + 0.001), (well, 0.003 + t), (0.0, 0.003 + t),
        ]  # fmt: skip
        return "plate", [Part("", "tableware", _solid(prof), "ceramic")]
    r, h = float(rng.uniform(0.06, 0.09)), float(rng.uniform(0.045, 0.07))
    prof = vessel_parts([0.0, h * 0.4, h], [r * 0.45, r * 0.85, r], 0.004, 0.006, None)[0]
    return "bowl", [Part("", "tableware", _revolve(prof), "ceramic")]


@family("book")
def book_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A book lying flat: a page block between two printed boards and a printed spine (the cover and the
    spine one design: the spine's material is the cover's, laid out as a spine)."""
    w, d, t = float(rng.uniform(0.13, 0.2)), float(rng.uniform(0.18, 0.26)), float(rng.uniform(0.012, 0.04))
    board, over = 0.002, 0.003  # the boards stand 3 mm proud of the pages on three sides
    pages = Shape("box", {"size": [_r(w - over), _r(d - 2 * over), _r(t - 2 * board)]})
    cover = Shape("box", {"size": [_r(w), _r(d), _r(board)]})
    spine = Shape("box", {"size": [_r(board), _r(d), _r(t)]})
    x_spine = -w / 2 - board / 2
    return "book", [
        Part("", "book", pages, "book_pages", offset=(_r(over / 2), 0.0, _r(t / 2))),
        Part("_cover", "book", cover, "book_cover", offset=(0.0, 0.0, _r(t - board / 2)), aspect=_r(w / d)),
        Part("_back", "book", cover, "book_cover", offset=(0.0, 0.0, _r(board / 2)), body=1),
        Part("_spine", "book", spine, "book_cover", offset=(_r(x_spine), 0.0, _r(t / 2)), body=1, layout="spine", aspect=_r(d / t)),
    ]


@family("carton", occluder=True)
def carton_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A printed cardboard box standing up: a cereal box, a tea box, a carton of juice."""
    kind = ("cereal", "tea", "juice")[int(rng.integers(3))]
    sx, sy, sz = {
        "cereal": rng.uniform([0.18, 0.06, 0.25], [0.24, 0.08, 0.3]),
        "tea": rng.uniform([0.07, 0.06, 0.1], [0.12, 0.08, 0.14]),
        "juice": rng.uniform([0.06, 0.06, 0.16], [0.075, 0.075, 0.22]),
    }[kind]
    shape = Shape("box", {"size": [_r(sx), _r(sy), _r(sz)]})
    return kind, [Part("", "carton", shape, "carton", offset=(0.0, 0.0, _r(sz / 2)), aspect=_r(max(sx, sy) / sz))]


@family("can", occluder=True)
def can_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A metal can with rolled rims and a printed label around it."""
    r, h = float(rng.uniform(0.028, 0.042)), float(rng.uniform(0.09, 0.13))
    prof = [
        (0.0, 0.002), (r - 0.004, 0.002), (r - 0.003, 0.0), (r - 0.001, 0.0), (r, 0.004), (r, h - 0.004),
        (r - 0.001, h), (r - 0.003, h), (r - 0.004, h - 0.002), (0.0, h - 0.002),
    ]  # fmt: skip
    z0, z1 = 0.012, h - 0.012
    band = Shape("revolve", {"profile": round_points([(r + CAP_GAP, z0), (r + CAP_GAP, z1)]), "segments": SEGMENTS, "outward": "right"})
    return "can", [
        Part("", "can", _solid(prof), "kitchenware"),
        Part("_label", "label", band, "label", aspect=_r(2 * np.pi * r / (z1 - z0))),
    ]


def _stem(top: float, rng) -> Shape:
    lean = rng.uniform(-0.004, 0.004, 2)
    path = [[0.0, 0.0, top - 0.006], [lean[0] * 0.5, lean[1] * 0.5, top + 0.006], [lean[0], lean[1], top + 0.014]]
    return _sweep(path, 0.0018, 8)


@family("fruit")
def fruit_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """An apple (dimples at both ends, a stem), an orange (slightly flattened, pitted peel), a lemon (pointed
    ends, lying on its side) or a banana (a curved, tapered five-sided tube)."""
    kind = ("apple", "orange", "lemon", "banana")[int(rng.integers(4))]
    if kind == "banana":
        length, r = float(rng.uniform(0.16, 0.21)), float(rng.uniform(0.016, 0.02))
        t = np.linspace(0.0, 1.0, 24)
        bend = float(rng.uniform(0.02, 0.035))
        path = np.stack([length * (t - 0.5), bend * (1 - (2 * t - 1) ** 2), r + 0.004 * np.sin(np.pi * t)], 1)
        radius = r * (0.25 + 0.75 * np.sin(np.pi * np.clip(t, 0.02, 0.98)) ** 0.5)
        return kind, [Part("", "fruit", _sweep(path, radius, 5, 0.9), "fruit", template="banana")]
    if kind == "lemon":
        r, half = float(rng.uniform(0.026, 0.032)), float(rng.uniform(0.036, 0.044))
        z = np.linspace(-half, half, 25)
        rad = r * np.sqrt(np.clip(1 - (z / half) ** 2, 0, 1)) ** 0.9
        tip = 0.006
        rad = np.where(np.abs(z) > half - tip, np.maximum(rad, 0.0), rad)
        prof = [(0.0, -half - 0.004), *zip(rad[1:-1], z[1:-1]), (0.0, half + 0.004)]
        # lying on its side: the revolve axis along x, then lifted to rest on z = 0
        return kind, [Part("", "fruit", _solid(prof, 32), "fruit", template="lemon", rotation=ON_SIDE)]
    r = float(rng.uniform(0.033, 0.045))
    if kind == "orange":
        squash = float(rng.uniform(0.88, 0.96))
        a = np.linspace(-np.pi / 2, np.pi / 2, 25)
        prof = [(r * np.cos(t), r * squash * (1 + np.sin(t))) for t in a]
        prof[0], prof[-1] = (0.0, 0.0), (0.0, 2 * r * squash)
        return kind, [Part("", "fruit", _solid(prof, 48), "fruit", template="orange")]
    a = np.linspace(-np.pi / 2, np.pi / 2, 25)
    h = 2 * r * float(rng.uniform(0.85, 0.95))
    prof = [(r * np.cos(t) * (1 - 0.1 * np.sin(t)), h / 2 * (1 + np.sin(t))) for t in a]
    dimple = 0.006
    prof = [(0.0, dimple * 0.6), *prof[2:-2], (0.0, h - dimple)]
    return kind, [
        Part("", "fruit", _solid(prof, 48), "fruit", template="apple"),
        Part("_stem", "fruit", _stem(h - dimple, rng), "fruit", template="stem"),
    ]


@family("plant")
def plant_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A potted plant: a terracotta or glazed pot, soil below its rim, 5-9 leaves on stems leaning out."""
    r, h = float(rng.uniform(0.045, 0.07)), float(rng.uniform(0.07, 0.11))
    prof = vessel_parts([0.0, h * 0.5, h], [r * 0.72, r * 0.86, r], 0.006, 0.008, None)[0]
    soil_z = h * float(rng.uniform(0.8, 0.9))
    inner = r * 0.86 - 0.006  # under the inner wall at the soil line: the soil disc stops short of it
    soil = _solid([(0.0, soil_z - 0.01), (inner * 0.92, soil_z - 0.01), (inner * 0.92, soil_z), (0.0, soil_z)], 48)
    parts = [Part("", "plant", _revolve(prof), "pot"), Part("_soil", "plant", soil, "plant", template="soil")]
    n = int(rng.integers(5, 10))
    for k in range(n):
        az = 2 * np.pi * (k + rng.uniform(-0.2, 0.2)) / n
        lean = float(rng.uniform(0.3, 0.8))  # radians from vertical
        length, width = float(rng.uniform(0.08, 0.15)), float(rng.uniform(0.025, 0.045))
        stem_l = max(float(rng.uniform(0.03, 0.07)), (h - soil_z + 0.01) / np.cos(lean))  # the leaf starts above the rim
        d = np.array([np.cos(az) * np.sin(lean), np.sin(az) * np.sin(lean), np.cos(lean)])
        base = np.array([0.0, 0.0, soil_z - 0.004])
        tip = base + stem_l * d
        parts.append(
            Part(f"_stem{k}", "plant", _sweep([base.tolist(), tip.tolist()], 0.0022, 8), "plant", template="leaf", body=2 if k else None)
        )
        s = np.linspace(0.0, 1.0, 9)
        half = width / 2 * np.sin(np.pi * s) ** 0.8
        leaf = [*zip(length * s, half), *zip(length * s[::-1][1:-1], -half[::-1][1:-1])]
        shape = Shape("extrude", {"outline": _outline(leaf), "thickness": 0.0012, "bend": _r(-rng.uniform(0.004, 0.012))})
        # the leaf's own frame: x out along the leaf (leaning a little lower than its stem), z its face
        rot = _rotation(yaw(az) @ _pitch_up(np.pi / 2 - lean - rng.uniform(0.1, 0.4)))
        parts.append(Part(f"_leaf{k}", "plant", shape, "plant", body=2, offset=tuple(_r(v) for v in tip), rotation=rot))
    return "plant", parts


@family("towel")
def towel_rand(rng: np.random.Generator) -> tuple[str, list[Part]]:
    """A folded towel or cloth: a soft slab with rounded folds (a stadium cross-section), 1-3 stacked."""
    w, d = float(rng.uniform(0.15, 0.28)), float(rng.uniform(0.12, 0.22))
    parts = []
    z = 0.0
    for k in range(int(rng.integers(1, 4))):
        t = float(rng.uniform(0.015, 0.035))
        a = np.linspace(-np.pi / 2, np.pi / 2, 9)
        right = [(w / 2 - t / 2 + t / 2 * np.cos(q), t / 2 * np.sin(q)) for q in a]
        left = [(-x, -y) for x, y in right]
        shape = Shape("extrude", {"outline": _outline([*right, *left]), "thickness": _r(d)})
        # the outline is the slab's cross-section in xz, the extrusion its depth along y
        parts.append(
            Part(f"_{k}" if k else "", "towel", shape, "towel", body=0 if k else None, offset=(0.0, 0.0, _r(z + t / 2)), rotation=UPRIGHT)
        )
        z += t + 0.0003
        w, d = w * float(rng.uniform(0.9, 1.0)), d * float(rng.uniform(0.9, 1.0))
    return "towel", parts
