"""The `room` layout: an indoor scene as Booster records them. Floor, walls, an optional ceiling and window
(a glass pane with the environment behind it), furniture whose tops are the support surfaces (a table, a
counter against a wall, a wall shelf), objects resting on them, a real object standing nearer the camera, and
a stereo rig at the table side (0.3-1.2 m from the objects, `camera.rig: table_side`) or the older far view of
the whole support (`far`), with a small roll. World: z up, the floor at z = 0."""

from __future__ import annotations

import numpy as np

from clearstereo.scenes.description.config import layout
from clearstereo.scenes.description.families import early_families, glass_families, occluder_families
from clearstereo.scenes.description.scene import StereoRig, look_at, to_matrix
from clearstereo.scenes.samplers.lights import add_sun, lamp_rand
from clearstereo.scenes.samplers.placement import Resting, eye_beside, object_rand, parts_vertices, place_objects, rig_rand
from clearstereo.scenes.samplers.room_shell import Shell, Support, ceiling_lights, glass_door, shell_rand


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
    front = np.arctan2(sup.front[1], sup.front[0])
    for _ in range(20):
        eye, target = eye_beside(
            rng, cfg, sup.to_world(cluster[0]), cluster[1], sup.top, lambda r: front + np.deg2rad(r.uniform(*cfg.camera.azimuth_deg))
        )
        inside = (np.abs(eye[:2]) < [w / 2 - 0.15, d / 2 - 0.15]).all() and 0.2 < eye[2] < h - 0.15
        if inside and not any(s.contains(eye[:2], 0.05) and eye[2] < s.top + 0.05 for s in supports):
            return eye, target
    return np.clip(eye, [-w / 2 + 0.15, -d / 2 + 0.15, 0.2], [w / 2 - 0.15, d / 2 - 0.15, h - 0.15]), target


def _occluder(rng, cfg, b, sup: Support, eye, target, pose, placed) -> dict:
    """A bottle, mug, printed carton or can standing on the support's edge nearer the camera than the cluster, towards an
    image edge: partly hides the objects as a real foreground object does. Records why when none fits."""

    families = tuple(f for f in occluder_families() if cfg.objects.families.get(f, 0.0) > 0)  # a family left out stays out
    if not families:
        return {"placed": False, "why": "no occluder family (container, mug, carton, can) has a weight in objects.families"}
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


def _resting(
    cfg, support: Support, disc: tuple[np.ndarray, float] | None = None, spot: np.ndarray | None = None, view: StereoRig | None = None
):
    """Proposals (for `place_objects`) resting on `support`, inside its rectangle: anywhere, inside `disc`
    ((local centre, radius)), at the world point `spot`, or where a random ray of the left camera `view` meets
    its top."""

    def propose(rng, family, shape, vertices):
        obj = Resting.draw(rng, cfg, vertices)
        room = support.half - obj.radius - 0.01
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
        return obj.at(support.to_world(local), support.top)

    return propose


def _rig_at(rng, cfg, main: Support, cluster, shell: Shell) -> tuple[StereoRig, np.ndarray, np.ndarray, np.ndarray]:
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


def _fill(rng, cfg, b, main: Support, shell: Shell, seen, placed: list) -> None:
    """After the glass: the families placed early (the user's assets), then the everyday things where the camera
    sees the main support, and a few objects on each other support."""
    lo, hi = cfg.objects.count
    rest = (max(lo - len(placed), 0), max(hi - len(placed), 0))
    families = cfg.objects.families
    for early in (f for f in early_families() if families.get(f, 0) > 0):  # their share of the rest, in view
        glassy = glass_families()
        share = families[early] / sum(w for f, w in families.items() if f not in glassy and w > 0)
        n = max(1, int(round(share * sum(rest) / 2)))
        before = len(placed)
        place_objects(rng, cfg, b, seen, count=(n, n), families={early: families[early]}, placed=placed)
        rest = (max(rest[0] - (len(placed) - before), 0), max(rest[1] - (len(placed) - before), 0))
        families = {f: w for f, w in families.items() if f != early}
    if any(w > 0 for f, w in families.items()):  # the far view: anywhere on the support
        place_objects(rng, cfg, b, seen, count=rest, placed=placed, families=families)
    for k, sup in enumerate(s for s in shell.supports if s is not main):
        place_objects(rng, cfg, b, _resting(cfg, sup), count=tuple(cfg.room.other_support_count), prefix=f"s{k}_")


def _light(rng, cfg, b, main: Support, shell: Shell) -> None:
    """Ceiling panels, lamps, and the sun where it has a way in (no ceiling, or an open window)."""
    w, d, h = shell.size
    centre = np.array([*main.centre, main.top])
    ceiling_lights(rng, cfg, b, centre, w, d, h, min(w, d) / 3)
    inside = np.array([w / 2 - 0.1, d / 2 - 0.1])
    for _ in range(int(rng.integers(cfg.lights.lamps[0], cfg.lights.lamps[1] + 1))):
        b.lights.append(lamp_rand(rng, cfg, h - 0.08, centre, min(w, d) / 3, inside=inside))
    if not shell.ceiling or (shell.window is not None and not shell.window["glazed"]):
        add_sun(rng, cfg, b, towards=np.array([0.0, 1.0]))  # the window's outside


@layout("room")
def room_rand(rng_cam, rng_obj, rng_light, cfg, b) -> StereoRig:
    shell = shell_rand(rng_obj, cfg, b)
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
    door = glass_door(rng_obj, b, eye, target, supports, w, d, avoid) if rng_obj.random() < cfg.objects.glass_door_prob else None
    _light(rng_light, cfg, b, main, shell)
    b.aim = {"target": target, "eye": eye, "size": shell.size, "ceiling": shell.ceiling}  # for the key light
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
