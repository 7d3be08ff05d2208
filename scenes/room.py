"""The `room` layout: an indoor scene as Booster records them. Floor, walls, an optional ceiling and window
(a glass pane with the environment behind it), furniture whose tops are the support surfaces (a table, a
counter against a wall, a wall shelf), objects resting on them, a real object standing nearer the camera, and
a stereo rig at the table side (0.3-1.2 m from the objects, `camera.rig: table_side`) or the older far view of
the whole support (`far`), with a small roll. World: z up, the floor at z = 0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.scenes import objects as fam
from clearstereo.scenes.families import glass_families, occluder_families
from clearstereo.scenes.lights import add_sun, colour_temperature, lamp_rand
from clearstereo.scenes.placement import bounds, object_rand, parts_vertices, place_objects, rig_rand
from clearstereo.scenes.scene import Shape, StereoRig, look_at, to_matrix, trs

# The world size of one texture tile on the room's surfaces: with 2048-pixel textures a texel is 0.2 mm, under a
# pixel of a 1280x720 camera at its closest (0.3 m, 75 degrees: 0.36 mm; 55 degrees: 0.24 mm).
TILE = 0.4
DOOR_TRIES = 40  # spots tried for a glass door before the room records that none was clear
WALL_T = 0.01  # a window's wall pieces and pane thickness scale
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


def _walls(rng, b, w: float, d: float, h: float, window: bool, glazed_prob: float) -> dict | None:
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


def _table(rng, b, name: str, centre, half, top: float, yaw: float) -> None:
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


def _supports(rng, b, w: float, d: float, h: float, rc) -> tuple[list[Support], int]:
    """A table in the room, often a counter along a side wall (clear of the table), sometimes a shelf on the
    back wall; and the counter's wall (-1 left, 1 right, 0 none)."""
    out = []
    half = np.array([rng.uniform(0.4, 0.8), rng.uniform(0.3, 0.45)])
    centre = np.array([rng.uniform(-w / 2 + 1.0, w / 2 - 1.0), rng.uniform(-0.2, d / 2 - 1.0)])
    top = rng.uniform(0.72, 0.78)
    yaw = rng.uniform(-0.3, 0.3)
    _table(rng, b, "table", centre, half, top, yaw)
    out.append(Support(top, centre, half, yaw, np.array([np.sin(yaw), -np.cos(yaw)])))
    counter_side = 0
    if rng.random() < rc.counter_prob:  # a counter along the left or right wall: a cabinet with a slab on top, clear of the table
        side = -1 if rng.random() < 0.5 else 1
        depth, length, ctop = rng.uniform(0.55, 0.65), rng.uniform(1.2, min(2.4, d - 0.4)), rng.uniform(0.88, 0.92)
        cx, cy = side * (w / 2 - depth / 2), rng.uniform(-d / 2 + length / 2 + 0.1, d / 2 - length / 2 - 0.1)
        counter = Support(ctop, np.array([cx - side * 0.01, cy]), np.array([(depth + 0.02) / 2, length / 2]), 0.0, np.array([-side, 0.0]))
        if not _overlaps(*_footprint(out[0]), *_footprint(counter)):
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


def _overlaps(a_lo, a_hi, b_lo, b_hi) -> bool:
    return bool((a_lo < b_hi).all() and (b_lo < a_hi).all())


def _footprint(sup: Support, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([sup.to_world(np.array([sx, sy]) * sup.half) for sx in (-1, 1) for sy in (-1, 1)])
    return corners.min(0) - margin, corners.max(0) + margin


def _glass_door(rng, b, eye, target, supports: list[Support], w: float, d: float, avoid: list[np.ndarray]) -> dict:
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
        clear = not any(_overlaps(lo, hi, *_footprint(sup)) for sup in supports) and not any(
            _overlaps(lo, hi, q[:2] - 0.2, q[:2] + 0.2) for q in [eye, *avoid]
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


def _ceiling_lights(rng, cfg, b, centre, w: float, d: float, h: float, spread: float) -> None:
    """Area lights as ceiling panels: level, facing down, wholly inside the room, each 1 cm below the last
    (two overlapping coplanar emitters would z-fight)."""
    for k in range(int(rng.integers(cfg.lights.area_lights[0], cfg.lights.area_lights[1] + 1))):
        offset = rng.uniform(-spread, spread, 2)
        size = min(float(rng.uniform(0.3, 0.6) * spread * 2), w - 0.2, d - 0.2)
        radiance = float(rng.uniform(*cfg.lights.area_radiance))
        room = np.array([w, d]) / 2 - size / 2 - 0.05
        xy = np.clip(centre[:2] + offset, -room, room)
        b.emitter(f"light{k}", trs((*xy, h - 0.02 - 0.01 * k), np.diag([1.0, -1.0, -1.0])), size, radiance, colour_temperature(rng, cfg)[0])


def _cluster(rng, cfg, sup: Support) -> tuple[np.ndarray, float]:
    """Where the main objects stand: a disc (local centre, radius) on the support, near its approached edge."""
    radius = float(min(rng.uniform(*cfg.objects.cluster_radius), *(sup.half - 0.02)))
    f = sup.local_front()
    u = np.array([-f[1], f[0]])
    depth, across = float(np.abs(sup.half @ np.abs(f))), float(np.abs(sup.half @ np.abs(u)))
    along = rng.uniform(-1.0, 1.0) * max(across - radius, 0.0)
    # a strip of 4-20 cm left free at the edge, for a foreground object between the camera and the cluster
    inward = max(depth - radius - rng.uniform(0.04, 0.2), radius - depth)
    return along * u + inward * f, radius


VIEW_MARGIN = 0.06  # share of the image width/height kept free at its edges when placing in view


def _seen_on(rng, rig: StereoRig, top: float) -> np.ndarray | None:
    """Where a left-camera ray through a random pixel (inside the image's margins) meets the plane z = top;
    None when it points above the horizon or too far (over 3 m) for a table."""
    m = VIEW_MARGIN
    x, y = rng.uniform(m, 1 - m) * rig.width, rng.uniform(m, 1 - m) * rig.height
    pose = np.asarray(rig.pose, dtype=np.float64)
    d = pose[:3, :3] @ np.array([(x - rig.cx) / rig.fx, (y - rig.cy) / rig.fy, 1.0])
    if d[2] >= -1e-6:
        return None
    t = (top - pose[2, 3]) / d[2]
    return (pose[:3, 3] + t * d)[:2] if 0 < t < 3.0 else None


def _table_side_eye(rng, cfg, sup: Support, cluster, supports: list[Support], w: float, d: float, h: float):
    """A rig standing at the support: the cluster fills `fill` of the image width from 0.3-1.2 m (camera.distance),
    `height` above the support top, pitched down by `pitch_deg`, from the approached side within `azimuth_deg`;
    never inside furniture or a wall (tries again, then keeps the nearest clear spot in the room)."""
    cam = cfg.camera
    centre = sup.to_world(cluster[0])
    target = np.array([*centre, sup.top + 0.06])  # about the objects' mid height
    tan_half = np.tan(np.deg2rad(np.mean(cam.hfov_deg)) / 2)
    for _ in range(20):
        dist = float(np.clip(cluster[1] / (rng.uniform(*cam.fill) * tan_half), *cam.distance))
        pitch = np.deg2rad(rng.uniform(*cam.pitch_deg))
        rise = float(np.clip(0.06 + dist * np.tan(pitch), *cam.height))
        az = np.arctan2(sup.front[1], sup.front[0]) + np.deg2rad(rng.uniform(*cam.azimuth_deg))
        eye = np.array([*(centre + dist * np.array([np.cos(az), np.sin(az)])), sup.top + rise])
        inside = (np.abs(eye[:2]) < [w / 2 - 0.15, d / 2 - 0.15]).all() and 0.2 < eye[2] < h - 0.15
        if inside and not any(s.contains(eye[:2], 0.05) and eye[2] < s.top + 0.05 for s in supports):
            return eye, target
    return np.clip(eye, [-w / 2 + 0.15, -d / 2 + 0.15, 0.2], [w / 2 - 0.15, d / 2 - 0.15, h - 0.15]), target


def _occluder(rng, cfg, b, sup: Support, eye, target, pose, placed) -> dict:
    """A bottle, mug, printed carton or can standing on the support's edge nearer the camera than the cluster, towards an
    image edge: partly hides the objects as a real foreground object does. Records why when none fits."""

    families = occluder_families()
    family = families[int(rng.integers(len(families)))]
    kind, parts = object_rand(rng, family, cfg)
    vertices = parts_vertices(parts)
    f = sup.local_front()
    depth = float(np.abs(sup.half @ np.abs(f)))
    cam, aim = sup.to_local(eye[:2]), sup.to_local(target[:2])
    side = sup.to_local(sup.centre + pose[:3, 0][:2]) * rng.choice([-1.0, 1.0])  # towards an image edge
    for _ in range(30):
        edge = depth - rng.uniform(0.03, 0.12)  # how far out along the approach direction: near the edge
        k = (edge - aim @ f) / ((cam - aim) @ f) if abs((cam - aim) @ f) > 1e-9 else 0.0
        local = aim + np.clip(k, 0.0, 1.0) * (cam - aim) + side * rng.uniform(0.02, 0.15)
        spot = sup.to_world(local)
        proposal = _resting(cfg, sup, spot=spot)(rng, family, parts[0].shape, vertices)
        if proposal is None:
            continue
        at, radius, transform = proposal
        if all(np.linalg.norm(at[:2] - q[:2]) > radius + r + 0.005 for q, r in placed):
            placed.append((at, radius))
            b.add_parts(f"occluder_{kind}", parts, transform)
            return {"placed": True, "family": family, "at": [round(float(v), 6) for v in at]}
    return {"placed": False, "why": "no free spot on the support between the camera and the objects in 30 tries"}


@dataclass
class _Shell:
    """The room around the objects: its size, whether it has a ceiling, its window and its supports."""

    size: np.ndarray  # (w, d, h)
    ceiling: bool
    window: dict | None
    supports: list[Support]


def _shell(rng, cfg, b) -> _Shell:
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
    window = _walls(rng, b, w, d, h, rng.random() < rc.window_prob, rc.glazed_prob)
    supports, counter_side = _supports(rng, b, w, d, h, rc)
    if rng.random() < rc.wall_mirror_prob:  # on a side wall without the counter
        mw, mh = rng.uniform(0.4, 0.9), rng.uniform(0.5, 1.0)
        side = -1.0 if counter_side == 1 else 1.0
        b.add(
            "wall_mirror",
            "mirror",
            Shape("box", {"size": [mw, 0.006, mh]}),
            trs((side * (w / 2 - 0.004), rng.uniform(-d / 4, d / 4), rng.uniform(1.0, 1.6)), fam.yaw(side * np.pi / 2)),
        )
    return _Shell(np.array([w, d, h]), ceiling, window, supports)


def _resting(
    cfg, support: Support, disc: tuple[np.ndarray, float] | None = None, spot: np.ndarray | None = None, view: StereoRig | None = None
):
    """Proposals (for `place_objects`) resting on `support`, inside its rectangle: anywhere, inside `disc`
    ((local centre, radius)), at the world point `spot`, or where a random ray of the left camera `view` meets
    its top."""
    scale_lo, scale_hi = cfg.objects.scale

    def propose(rng, family, shape, vertices):
        s = float(rng.uniform(scale_lo, scale_hi))
        rot = fam.yaw(rng.uniform(0, 2 * np.pi))
        lo, hi = bounds(vertices, rot, s)
        radius = float(np.linalg.norm((hi - lo)[:2]) / 2)
        room = support.half - radius - 0.01
        if (room <= 0).any():
            return None
        at = _seen_on(rng, view, support.top) if view is not None else spot
        if view is not None and at is None:
            return None
        if at is not None:
            local = support.to_local(at)
            if (np.abs(local) > room).any():
                return None
        elif disc is None:
            local = np.array([rng.uniform(-room[0], room[0]), rng.uniform(-room[1], room[1])])
        else:
            r, a = disc[1] * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi)
            local = disc[0] + r * np.array([np.cos(a), np.sin(a)])
            if (np.abs(local) > room).any():
                return None
        xy = support.to_world(local)
        offset = -(lo + hi) / 2
        pos = np.array([xy[0] + offset[0], xy[1] + offset[1], support.top - lo[2] + fam.TABLE_GAP])
        return np.array([xy[0], xy[1], support.top]), radius, np.asarray(trs(pos, rot, s))

    return propose


def _rig_at(rng, cfg, main: Support, cluster, shell: _Shell) -> tuple[StereoRig, np.ndarray, np.ndarray, np.ndarray]:
    """The stereo rig at the table side of the cluster (or the far view of the whole support), with a small
    roll: (rig, eye, target, pose)."""
    cam = cfg.camera
    w, d, h = shell.size
    if cluster is not None:
        eye, target = _table_side_eye(rng, cfg, main, cluster, shell.supports, w, d, h)
    else:  # the far view: a point above the main support seen from its front
        target = np.array([*main.to_world(np.array([rng.uniform(-0.5, 0.5) * main.half[0], 0.0])), main.top + rng.uniform(0.03, 0.15)])
        dist = rng.uniform(*cam.distance)
        elev = np.deg2rad(rng.uniform(*cam.elevation_deg))
        az = np.arctan2(main.front[1], main.front[0]) + np.deg2rad(rng.uniform(*cam.azimuth_deg))
        eye = target + dist * np.array([np.cos(az) * np.cos(elev), np.sin(az) * np.cos(elev), np.sin(elev)])
        eye = np.clip(eye, [-w / 2 + 0.1, -d / 2 + 0.1, 0.3], [w / 2 - 0.1, d / 2 - 0.1, h - 0.15])
    pose = np.asarray(look_at(eye, target))
    roll = np.deg2rad(rng.uniform(*cam.roll_deg))
    c, s = np.cos(roll), np.sin(roll)
    pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return rig_rand(rng, cfg, to_matrix(pose)), eye, target, pose


def _fill(rng, cfg, b, main: Support, shell: _Shell, seen, placed: list) -> None:
    """After the glass: the user's assets, then the everyday things where the camera sees the main support,
    and a few objects on each other support."""
    lo, hi = cfg.objects.count
    rest = (max(lo - len(placed), 0), max(hi - len(placed), 0))
    families = cfg.objects.families
    if families.get("asset", 0) > 0:  # the user's own assets next, before clutter fills the view: their share of the rest
        share = families["asset"] / sum(w for f, w in families.items() if f not in glass_families() and w > 0)
        n = max(1, int(round(share * sum(rest) / 2)))
        before = len(placed)
        place_objects(rng, cfg, b, seen, count=(n, n), families={"asset": families["asset"]}, placed=placed)
        rest = (max(rest[0] - (len(placed) - before), 0), max(rest[1] - (len(placed) - before), 0))
        families = {f: w for f, w in families.items() if f != "asset"}
    if any(w > 0 for f, w in families.items()):  # the far view: anywhere on the support
        place_objects(rng, cfg, b, seen, count=rest, placed=placed, families=families)
    for k, sup in enumerate(s for s in shell.supports if s is not main):
        place_objects(rng, cfg, b, _resting(cfg, sup), count=tuple(cfg.room.other_support_count), prefix=f"s{k}_")


def _light(rng, cfg, b, main: Support, shell: _Shell) -> None:
    """Ceiling panels, lamps, and the sun where it has a way in (no ceiling, or an open window)."""
    w, d, h = shell.size
    centre = np.array([*main.centre, main.top])
    _ceiling_lights(rng, cfg, b, centre, w, d, h, min(w, d) / 3)
    inside = np.array([w / 2 - 0.1, d / 2 - 0.1])
    for _ in range(int(rng.integers(cfg.lights.lamps[0], cfg.lights.lamps[1] + 1))):
        b.lights.append(lamp_rand(rng, cfg, h - 0.08, centre, min(w, d) / 3, inside=inside))
    if not shell.ceiling or (shell.window is not None and not shell.window["glazed"]):
        add_sun(rng, cfg, b, towards=np.array([0.0, 1.0]))  # the window's outside


def room_rand(rng_cam, rng_obj, rng_light, cfg, b) -> StereoRig:
    shell = _shell(rng_obj, cfg, b)
    supports = shell.supports
    other = len(supports) > 1 and rng_obj.random() < cfg.room.other_support_prob
    main = supports[int(rng_obj.integers(len(supports)))] if other else supports[0]
    table_side = cfg.camera.rig == "table_side"
    cluster = _cluster(rng_obj, cfg, main) if table_side else None
    # glass first (Booster's scenes are about it), then everything the families weight, in the same cluster
    glass = {f: w for f, w in cfg.objects.families.items() if f in glass_families() and w > 0}
    placed = place_objects(rng_obj, cfg, b, _resting(cfg, main, cluster), count=cfg.objects.glass_count, families=glass) if glass else []
    rig, eye, target, pose = _rig_at(rng_cam, cfg, main, cluster, shell)
    _fill(rng_obj, cfg, b, main, shell, _resting(cfg, main, view=rig if table_side else None), placed)

    avoid: list[np.ndarray] = []
    occluder = None
    if rng_obj.random() < cfg.objects.occluder_prob:  # a real object standing nearer the camera, towards an image edge
        occluder = _occluder(rng_obj, cfg, b, main, eye, target, pose, placed)
        if occluder["placed"]:
            avoid.append(np.asarray(occluder.pop("at")))
    w, d, _ = shell.size
    door = _glass_door(rng_obj, b, eye, target, supports, w, d, avoid) if rng_obj.random() < cfg.objects.glass_door_prob else None
    _light(rng_light, cfg, b, main, shell)
    b.info["exposure"] = cfg.camera.exposure
    b.info["room"] = {
        "size": [round(float(v), 6) for v in shell.size],
        "window": shell.window,
        "supports": len(supports),
        "glass_door": door,
        "occluder": occluder,
        "rig": cfg.camera.rig,
    }
    return rig
