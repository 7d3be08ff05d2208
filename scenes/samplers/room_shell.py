"""The room layout's structure: floor, walls with a window, a ceiling, the furniture whose tops are the
supports, a wall mirror, a glass door, ceiling panels. World: z up, the floor at z = 0 (`scenes.samplers.room` fills it)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.scenes.description.scene import Shape, trs
from clearstereo.scenes.samplers import objects as fam
from clearstereo.scenes.samplers.lights import colour_temperature

# The world size of one texture tile on the room's surfaces: with 2048-pixel textures a texel is 0.2 mm, under a
# pixel of a 1280x720 camera at its closest (0.3 m, 75 degrees: 0.36 mm; 55 degrees: 0.24 mm).
TILE = 0.4
DOOR_TRIES = 40  # spots tried for a glass door before the room records that none was clear
FACING = {  # rotation taking a quad's +z to face into the room from each wall
    "back": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),  # at +y, faces -y
    "front": np.array([[-1.0, 0, 0], [0, 0, 1], [0, 1, 0]]),  # at -y, faces +y
    "left": np.array([[0, 0, 1.0], [-1, 0, 0], [0, 1, 0]]),  # at -x, faces +x
    "right": np.array([[0, 0, -1.0], [1, 0, 0], [0, 1, 0]]),  # at +x, faces -x
}


@dataclass
class Support:
    """A horizontal surface objects rest on: its top height and its rectangle (centre, half sizes, yaw)."""

    top: float
    centre: np.ndarray  # (x, y)
    half: np.ndarray  # half extents along its own x and y
    yaw: float
    front: np.ndarray  # unit (x, y) direction from which it is approached (the camera side)

    def to_world(self, local_xy: np.ndarray) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return self.centre + np.array([[c, -s], [s, c]]) @ local_xy

    def to_local(self, xy: np.ndarray) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, s], [-s, c]]) @ (np.asarray(xy) - self.centre)

    def local_front(self) -> np.ndarray:
        """The approach direction in the support's own frame (its local -y for a table, +-x for a counter)."""
        return self.to_local(self.centre + self.front)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> bool:
        return bool((np.abs(self.to_local(xy)) <= self.half + margin).all())


def walls(rng, b, w: float, d: float, h: float, window: bool, glazed_prob: float) -> dict | None:
    """Four walls facing in; the back one with a window opening and its pane when `window`."""
    info = None
    paint = b.material("wall")  # one paint, plaster or tile for every wall of the room
    for side, (cx, cy, length) in {"back": (0, d / 2, w), "front": (0, -d / 2, w), "left": (-w / 2, 0, d), "right": (w / 2, 0, d)}.items():
        rot = FACING[side]
        if side != "back" or not window:
            b.add(f"wall_{side}", "wall", Shape("quad", {"size": [length, h], "tile": TILE}), trs((cx, cy, h / 2), rot), material=paint)
            continue
        ww, wh = rng.uniform(0.8, 1.6), rng.uniform(0.8, 1.3)
        wx, wz = rng.uniform(-w / 2 + ww / 2 + 0.3, w / 2 - ww / 2 - 0.3), rng.uniform(0.9 + wh / 2, min(h - 0.2 - wh / 2, 2.2))
        x0, x1, z0, z1 = wx - ww / 2, wx + ww / 2, wz - wh / 2, wz + wh / 2
        pieces = {  # the wall around the opening: left, right, below, above (x centre, z centre, width, height)
            "l": ((x0 - w / 2) / 2, h / 2, x0 + w / 2, h),
            "r": ((x1 + w / 2) / 2, h / 2, w / 2 - x1, h),
            "b": (wx, z0 / 2, ww, z0),
            "t": (wx, (z1 + h) / 2, ww, h - z1),
        }
        for k, (px, pz, sw, sh) in pieces.items():
            b.add(f"wall_back_{k}", "wall", Shape("quad", {"size": [sw, sh], "tile": TILE}), trs((px, cy, pz), rot), material=paint)
        glazed = bool(rng.random() < glazed_prob)  # else an open window: the sun's light comes in only through an opening
        if glazed:  # (a path tracer cannot carry a parallel light through a glass pane)
            # 2 cm behind the wall and 4 cm larger than the opening on each side (hidden by the wall): a ray
            # through the opening at any angle meets the pane, no crack of sky at its edges
            pane = [round(ww + 0.08, 6), 0.006, round(wh + 0.08, 6)]
            b.add("window", "window", Shape("box", {"size": pane}), trs((wx, cy + 0.02, wz)))
        info = {k: round(float(v), 6) for k, v in {"x": wx, "z": wz, "width": ww, "height": wh}.items()} | {"glazed": glazed}
    return info


def table(rng, b, name: str, centre, half, top: float, yaw: float) -> None:
    thick = rng.uniform(0.025, 0.05)
    rot = fam.yaw(yaw)
    b.add(
        f"{name}_top",
        "furniture",
        Shape("box", {"size": [2 * half[0], 2 * half[1], thick], "tile": TILE}),
        trs((*centre, top - thick / 2), rot),
    )
    material = b.objects[-1].material  # legs of the same wood/stone as the top
    leg = rng.uniform(0.03, 0.06)
    for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        local = np.array([sx * (half[0] - leg), sy * (half[1] - leg)])
        c, s = np.cos(yaw), np.sin(yaw)
        xy = np.asarray(centre) + np.array([[c, -s], [s, c]]) @ local
        b.add(
            f"{name}_leg{k}",
            "furniture",
            Shape("box", {"size": [leg, leg, top - thick], "tile": TILE}),
            trs((*xy, (top - thick) / 2), rot),
            material=material,
        )


def furniture(rng, b, w: float, d: float, h: float, rc) -> tuple[list[Support], int]:
    """A table in the room, often a counter along a side wall (clear of the table), sometimes a shelf on the
    back wall; and the counter's wall (-1 left, 1 right, 0 none)."""
    out = []
    half = np.array([rng.uniform(0.4, 0.8), rng.uniform(0.3, 0.45)])
    centre = np.array([rng.uniform(-w / 2 + 1.0, w / 2 - 1.0), rng.uniform(-0.2, d / 2 - 1.0)])
    top = rng.uniform(0.72, 0.78)
    yaw = rng.uniform(-0.3, 0.3)
    table(rng, b, "table", centre, half, top, yaw)
    out.append(Support(top, centre, half, yaw, np.array([np.sin(yaw), -np.cos(yaw)])))
    counter_side = 0
    if rng.random() < rc.counter_prob:  # a counter along the left or right wall: a cabinet with a slab on top, clear of the table
        side = -1 if rng.random() < 0.5 else 1
        depth, length, ctop = rng.uniform(0.55, 0.65), rng.uniform(1.2, min(2.4, d - 0.4)), rng.uniform(0.88, 0.92)
        cx, cy = side * (w / 2 - depth / 2), rng.uniform(-d / 2 + length / 2 + 0.1, d / 2 - length / 2 - 0.1)
        counter = Support(ctop, np.array([cx - side * 0.01, cy]), np.array([(depth + 0.02) / 2, length / 2]), 0.0, np.array([-side, 0.0]))
        if not overlaps(*footprint(out[0]), *footprint(counter)):
            b.add(
                "counter_body",
                "furniture",
                Shape("box", {"size": [depth, length, ctop - 0.03], "tile": TILE}),
                trs((cx, cy, (ctop - 0.03) / 2)),
            )
            b.add(
                "counter_top",
                "furniture",
                Shape("box", {"size": [depth + 0.02, length, 0.03], "tile": TILE}),
                trs((cx - side * 0.01, cy, ctop - 0.015)),
            )
            out.append(counter)
            counter_side = side
    if rng.random() < rc.shelf_prob:  # a shelf board on the back wall
        length, depth, stop = rng.uniform(0.7, 1.2), rng.uniform(0.22, 0.3), rng.uniform(1.1, 1.6)
        sx = rng.uniform(-w / 2 + length / 2 + 0.2, w / 2 - length / 2 - 0.2)
        b.add(
            "shelf", "furniture", Shape("box", {"size": [length, depth, 0.025], "tile": TILE}), trs((sx, d / 2 - depth / 2, stop - 0.0125))
        )
        out.append(Support(stop, np.array([sx, d / 2 - depth / 2]), np.array([length / 2, depth / 2]), 0.0, np.array([0.0, -1.0])))
    return out, counter_side


def overlaps(a_lo, a_hi, b_lo, b_hi) -> bool:
    return bool((a_lo < b_hi).all() and (b_lo < a_hi).all())


def footprint(sup: Support, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([sup.to_world(np.array([sx, sy]) * sup.half) for sx in (-1, 1) for sy in (-1, 1)])
    return corners.min(0) - margin, corners.max(0) + margin


def glass_door(rng, b, eye, target, supports: list[Support], w: float, d: float, avoid: list[np.ndarray]) -> dict:
    """A glass door or shower screen standing on the floor, in a thin metal frame: between the camera and the
    objects with one of its edges in view (part of the picture is seen through it), or, when the camera stands
    within 0.7 m of the objects, behind them (the room beyond is seen through it). Where it does not fit (every
    spot tried cuts a wall or furniture, or stands at the camera or a point of `avoid`) the record says why."""
    view = (target - eye)[:2]
    dist = float(np.linalg.norm(view))
    behind = dist < 0.7
    ahead = view / dist
    side = np.array([-ahead[1], ahead[0]])
    width, height, pane_t, bar = rng.uniform(0.7, 1.0), rng.uniform(1.8, 2.05), 0.008, 0.025
    for _attempt in range(DOOR_TRIES):
        reach = dist + rng.uniform(0.6, 1.6) if behind else dist * rng.uniform(0.2, 0.6)
        centre = eye[:2] + ahead * reach + side * rng.choice([-1.0, 1.0]) * rng.uniform(0.25, 0.5) * width
        yaw = float(np.arctan2(ahead[1], ahead[0]) + np.pi / 2 + rng.uniform(-0.35, 0.35))  # its face to the camera
        rot = fam.yaw(yaw)
        # its footprint (with the frame) against the walls, the furniture and the camera
        half = np.abs(rot[:2, :2]) @ np.array([width / 2 + bar, pane_t / 2 + bar])
        lo, hi = centre - half, centre + half
        inside = (lo > [-w / 2 + 0.05, -d / 2 + 0.05]).all() and (hi < [w / 2 - 0.05, d / 2 - 0.05]).all()
        clear = not any(overlaps(lo, hi, *footprint(sup)) for sup in supports) and not any(
            overlaps(lo, hi, q[:2] - 0.2, q[:2] + 0.2) for q in [eye, *avoid]
        )
        if inside and clear:
            break
    else:
        return {"placed": False, "why": f"no spot clear of the walls, furniture and camera in {DOOR_TRIES} tries"}
    b.add(
        "glass_door",
        "glass_door",
        Shape("box", {"size": [round(width, 6), pane_t, round(height, 6)]}),
        trs((*centre, fam.TABLE_GAP + height / 2), rot),
    )
    frame = None
    for k, (x, z, sx, sz) in enumerate(  # side bars from the floor up (flush with the pane's edges), a top bar
        (
            (-(width + bar) / 2, (height + bar) / 2, bar, height + bar),
            ((width + bar) / 2, (height + bar) / 2, bar, height + bar),
            (0.0, height + bar / 2, width, bar),
        )
    ):
        pos = np.array([*centre, fam.TABLE_GAP]) + rot @ np.array([x, 0.0, z])
        b.add(f"door_frame{k}", "frame", Shape("box", {"size": [round(sx, 6), bar, round(sz, 6)]}), trs(pos, rot), material=frame)
        frame = b.objects[-1].material  # one metal for the whole frame
    return {"placed": True, "where": "behind" if behind else "between", "width": round(float(width), 6), "height": round(float(height), 6)}


def ceiling_lights(rng, cfg, b, centre, w: float, d: float, h: float, spread: float) -> None:
    """Area lights as ceiling panels: level, facing down, wholly inside the room, each 1 cm below the last
    (two overlapping coplanar emitters would z-fight)."""
    for k in range(int(rng.integers(cfg.lights.area_lights[0], cfg.lights.area_lights[1] + 1))):
        offset = rng.uniform(-spread, spread, 2)
        size = min(float(rng.uniform(0.3, 0.6) * spread * 2), w - 0.2, d - 0.2)
        radiance = float(rng.uniform(*cfg.lights.area_radiance))
        room = np.array([w, d]) / 2 - size / 2 - 0.05
        xy = np.clip(centre[:2] + offset, -room, room)
        b.emitter(f"light{k}", trs((*xy, h - 0.02 - 0.01 * k), np.diag([1.0, -1.0, -1.0])), size, radiance, colour_temperature(rng, cfg)[0])


@dataclass
class Shell:
    """The room around the objects: its size, whether it has a ceiling, its window and its supports."""

    size: np.ndarray  # (w, d, h)
    ceiling: bool
    window: dict | None
    supports: list[Support]


def shell_rand(rng, cfg, b) -> Shell:
    """Floor, ceiling, walls with a window, the furniture (the supports) and a wall mirror."""
    rc = cfg.room
    w, d, h = rng.uniform(*rc.width), rng.uniform(*rc.depth), rng.uniform(*rc.height)
    b.add("floor", "floor", Shape("quad", {"size": [w, d], "tile": TILE}), trs((0, 0, 0)))
    ceiling = bool(rng.random() < rc.ceiling_prob)
    if ceiling:
        b.add(
            "ceiling",
            "wall",
            Shape("quad", {"size": [w, d], "tile": TILE}),
            trs((0, 0, h), np.diag([1.0, -1.0, -1.0])),
            role="ceiling",
        )
    window = walls(rng, b, w, d, h, rng.random() < rc.window_prob, rc.glazed_prob)
    supports, counter_side = furniture(rng, b, w, d, h, rc)
    if rng.random() < rc.wall_mirror_prob:  # on a side wall without the counter
        mw, mh = rng.uniform(0.4, 0.9), rng.uniform(0.5, 1.0)
        side = -1.0 if counter_side == 1 else 1.0
        b.add(
            "wall_mirror",
            "mirror",
            Shape("box", {"size": [mw, 0.006, mh]}),
            trs((side * (w / 2 - 0.004), rng.uniform(-d / 4, d / 4), rng.uniform(1.0, 1.6)), fam.yaw(side * np.pi / 2)),
            role="mirror",
        )
    return Shell(np.array([w, d, h]), ceiling, window, supports)
