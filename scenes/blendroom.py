"""The `blend` layout: a user's `.blend` (scene.world.blend) as the room, our objects on its support surfaces.

Supports are found from the geometry: upward faces (within 10 degrees of +z) at a height in
`world.support_height`, joined where they share vertices into surfaces of at least `world.support_area`,
with `world.clearance` free above. An object stands on one only where every point of its footprint rests on
it (rays down from just above meet that surface) and its box meets none of the room's triangles; objects
keep clear of each other as in every layout. The stereo rig stands at the support as in the room preset
(table-side framing), in free space: no mesh within 10 cm, nothing between it and the objects, not inside a
closed mesh (no ray from it meets a back face first), inside the room where the objects' is closed (most rays
from it meet the room); or it is one of the file's cameras (`world.cameras`).

The file's triangles become one object per material (shape kind `blend`), classed by `materials.blendmat`;
its lights and world are converted for renderers other than Blender, which renders the file itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from clearstereo.materials.blendmat import EXACT, Unclassified, blend_material
from clearstereo.scenes import objects as fam
from clearstereo.scenes.blendfile import BlendWorld, read_blend
from clearstereo.scenes.scene import Environment, Light, Shape, StereoRig, look_at, to_matrix, trs
from clearstereo.schema import SchemaError

UP_COS = np.cos(np.deg2rad(10.0))
HEIGHT_BIN = 0.005  # metres: upward faces this close in height are one surface (if they touch)
REST_TOL = 0.002  # metres: a footprint point rests on the support if the surface is this close to its top
GLASS_FAMILIES = ("container", "glassware")
EYE_CLEARANCE = 0.1
MIN_ROOM = 0.06  # metres: the cluster's centre has a disc this large of its support around it
ENCLOSED = 0.7  # share of probe directions from the rig that must meet the room (a window or door lets a few out)
_PROBE_DIRS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [1, 1, 1], [-1, -1, 1], [1, -1, -1], [-1, 1, -1]],
    dtype=np.float64,
)
_PROBE_DIRS /= np.linalg.norm(_PROBE_DIRS, axis=1, keepdims=True)


@dataclass
class GeoSupport:
    """An upward surface of the world: its height, triangles (n, 3, 3), area and xy bounds."""

    top: float
    tri: np.ndarray
    area: float
    lo: np.ndarray
    hi: np.ndarray

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """An area-weighted random point (x, y) on it."""
        a = np.linalg.norm(np.cross(self.tri[:, 1] - self.tri[:, 0], self.tri[:, 2] - self.tri[:, 0]), axis=1)
        k = int(rng.choice(len(a), p=a / a.sum()))
        r1, r2 = rng.random(2)
        s = np.sqrt(r1)
        p = (1 - s) * self.tri[k, 0] + s * (1 - r2) * self.tri[k, 1] + s * r2 * self.tri[k, 2]
        return p[:2]


class WorldGeometry:
    """The world's triangles for placement: first hits (Embree, float32: placement needs no more) and the
    triangles' boxes and normals."""

    def __init__(self, world: BlendWorld):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh as EmbreeMesh

        tri = np.concatenate([m.triangles for m in world.groups.values()])
        self.tri = tri
        self._scene = rtcore_scene.EmbreeScene()
        EmbreeMesh(self._scene, np.ascontiguousarray(tri, dtype=np.float32))
        self.box_lo, self.box_hi = tri.min(1), tri.max(1)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        self.unit_normal = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)

    def intersect(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(t, triangle index or -1) of each ray's first hit; t is inf where nothing is hit."""
        r = self._scene.run(np.ascontiguousarray(origins, np.float32), np.ascontiguousarray(dirs, np.float32), output=1)
        prim = np.asarray(r["primID"], dtype=np.int64)
        t = np.where(prim >= 0, np.asarray(r["tfar"], dtype=np.float64) * 1.0, np.inf)
        return t, prim

    def rests(self, xy: np.ndarray, top: float) -> np.ndarray:
        """Whether each point (x, y) has the surface at height `top` right under it (an upward face)."""
        h = 0.01
        o = np.column_stack([xy, np.full(len(xy), top + h)])
        d = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
        t, prim = self.intersect(o, d)
        up = self.unit_normal[np.maximum(prim, 0), 2] > UP_COS
        return (prim >= 0) & up & (np.abs(t - h) <= REST_TOL)

    def box_free(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """No world triangle's box meets the box (lo, hi) (conservative: boxes, not triangles)."""
        hit = (self.box_lo <= hi).all(1) & (self.box_hi >= lo).all(1)
        return not hit.any()

    def first_hit(self, origin: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        o = np.broadcast_to(origin, dirs.shape).copy()
        return self.intersect(o, dirs)


def find_supports(
    world: BlendWorld, geo: WorldGeometry, height: tuple[float, float], min_area: float, clearance: float
) -> list[GeoSupport]:
    """The world's support surfaces, largest first."""
    tri = geo.tri
    up = geo.unit_normal[:, 2] > UP_COS
    z = tri[:, :, 2].mean(1)
    idx = np.nonzero(up & (z >= height[0]) & (z <= height[1]))[0]
    if not len(idx):
        return []
    # free space above each candidate face's centre
    c = tri[idx].mean(1)
    t, _ = geo.intersect(c + [0.0, 0.0, 1e-4], np.tile([0.0, 0.0, 1.0], (len(idx), 1)))
    idx = idx[t >= clearance]
    if not len(idx):
        return []
    # faces that share a vertex (rounded to 0.1 mm) and a height bin are one surface: union-find over vertices
    key = np.round(tri[idx] / 1e-4).astype(np.int64).reshape(-1, 3)
    _, vid = np.unique(key, axis=0, return_inverse=True)
    vid = vid.reshape(-1, 3)
    hbin = np.round(z[idx] / HEIGHT_BIN).astype(np.int64)
    parent = np.arange(len(idx))
    first: dict[tuple[int, int], int] = {}

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for f in range(len(idx)):
        for v in vid[f]:
            k = (int(v), int(hbin[f]))
            g = first.setdefault(k, f)
            if g != f:
                ra, rb = root(f), root(g)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(f) for f in range(len(idx))])
    out = []
    for r in np.unique(roots):
        t3 = tri[idx[roots == r]]
        area = float(0.5 * np.linalg.norm(np.cross(t3[:, 1] - t3[:, 0], t3[:, 2] - t3[:, 0]), axis=1).sum())
        if area >= min_area:
            top = float(t3[:, :, 2].max())
            out.append(GeoSupport(top, t3, area, t3[:, :, :2].reshape(-1, 2).min(0), t3[:, :, :2].reshape(-1, 2).max(0)))
    return sorted(out, key=lambda s: -s.area)


def _where(cfg) -> str:
    return f"scene.world.blend ({cfg.world.blend})"


def _materials(b, cfg, world: BlendWorld) -> tuple[dict, list[str]]:
    records, refusals = {}, []
    for name in world.groups:
        try:
            m, rec = blend_material(name, world.materials.get(name), cfg.world.materials, b.library, b.rng)
        except Unclassified as e:
            raise SchemaError(f"{_where(cfg)}: {e}; name it in scene.world.materials (a pattern -> a material kind or template)") from None
        key = f"world_{len(b.materials):03d}"
        b.materials[key] = m
        b.add(f"world_{name}", "world", Shape("blend", {"path": str(world.path), "material": name}), trs(), material=key)
        records[name] = {"key": key, "triangles": len(world.groups[name].faces), **rec}
        if rec["mitsuba"].startswith("refused"):
            refusals.append(f"material {name!r}: {rec['mitsuba'][len('refused: ') :]}")
    return records, refusals


def _lights(b, world: BlendWorld) -> list[str]:
    """The file's lights as ours (what renderers other than Blender draw); returns what cannot be drawn as Cycles does."""
    refusals = []
    for k, lt in enumerate(world.lights):
        colour = np.asarray(lt["color"], dtype=np.float64)
        name = lt["name"]
        if lt["type"] in ("POINT", "SPOT") and lt["radius"] > 0:
            refusals.append(f"light {name!r}: radius {lt['radius']:.3g} m (soft shadows; Mitsuba's point and spot lights have none)")
        if lt["type"] == "POINT":
            b.lights.append(Light("point", tuple(colour * lt["energy"] / (4 * np.pi)), tuple(lt["position"])))
        elif lt["type"] == "SPOT":
            if lt["spot_blend"] > EXACT:
                refusals.append(f"light {name!r}: spot blend {lt['spot_blend']:.3g} (a soft edge)")
            cone = float(np.clip(np.degrees(lt["spot_size"] / 2), 0.1, 89.9))
            b.lights.append(Light("spot", tuple(colour * lt["energy"] / (4 * np.pi)), tuple(lt["position"]), tuple(lt["direction"]), cone))
        elif lt["type"] == "SUN":
            if lt["angle"] > 1e-3:
                refusals.append(f"light {name!r}: sun angle {np.degrees(lt['angle']):.3g} degrees (soft shadows)")
            b.lights.append(Light("sun", tuple(colour * lt["energy"]), direction=tuple(lt["direction"])))
        elif lt["type"] == "AREA":
            if not lt["visible_camera"]:  # as Cycles' default: no surface for the labels, and none Mitsuba can draw
                refusals.append(f"light {name!r}: an area light invisible to the camera (Mitsuba's area lights are seen)")
                continue
            if lt["shape"] not in ("SQUARE", "RECTANGLE"):
                refusals.append(f"light {name!r}: a {lt['shape'].lower()} area light (only squares and rectangles)")
            sx, sy = lt["size"]
            radiance = lt["energy"] / (np.pi * sx * sy)  # Lambertian flux of radiance L over area A: pi L A
            m = np.eye(4)
            ax, ay = np.asarray(lt["axes"][0]), np.asarray(lt["axes"][1])
            m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = ax, -ay, np.asarray(lt["direction"]), lt["position"]
            key = f"world_light{k:03d}"
            from clearstereo.materials.spec import Material

            b.materials[key] = Material(kind="emitter", color=tuple(colour * radiance))
            b.add(f"world_light_{name}", "world_light", Shape("quad", {"size": [sx, sy]}), m, material=key)
    return refusals


def _environment(world: BlendWorld) -> tuple[Environment, list[str]]:
    """The file's world as a constant or an environment map; anything else is drawn black and refused."""
    black = Environment(kind="constant", color=(0.0, 0.0, 0.0))
    tree = world.world
    if tree is None or tree["output"] is None:
        return black, []
    surface = tree["nodes"][tree["output"]]["inputs"].get("Surface", {})
    if "link" not in surface:
        return black, []
    src = tree["nodes"][surface["link"][0]]
    if src["type"] != "ShaderNodeBackground":
        return black, [f"world: a {src['type']} (only a Background of a colour or an environment image)"]
    strength = src["inputs"].get("Strength", {}).get("value")
    colour = src["inputs"].get("Color", {})
    if strength is None:
        return black, ["world: Background strength from a node"]
    if "link" not in colour:
        return Environment(kind="constant", color=tuple(colour["value"][:3]), intensity=float(strength)), []
    tex = tree["nodes"][colour["link"][0]]
    img = tex.get("image", {})
    if (
        tex["type"] != "ShaderNodeTexEnvironment"
        or tex["inputs"].get("Vector", {}).get("link")
        or tex.get("projection") != "EQUIRECTANGULAR"
    ):
        return black, [f"world: colour from {colour['link'][0]!r} (only an equirectangular Environment Texture)"]
    if not img.get("path") or not img["path"].lower().endswith((".exr", ".hdr")):
        return black, [f"world: environment image {img.get('name')!r} is not an OpenEXR or .hdr file"]
    return Environment(kind="envmap", path=img["path"], intensity=float(strength)), []


def _user_rig(rng, cfg, world: BlendWorld) -> tuple[StereoRig, str]:
    names = cfg.world.cameras
    name = names[int(rng.integers(len(names)))]
    if name not in world.cameras:
        raise SchemaError(f"scene.world.cameras: {_where(cfg)} has no camera {name!r} (it has: {', '.join(world.cameras) or 'none'})")
    c = world.cameras[name]
    if c["type"] != "PERSP":
        raise SchemaError(f"scene.world.cameras: camera {name!r} is {c['type'].lower()}, expected a perspective camera")
    w, h = cfg.width, cfg.height
    # Blender's sensor fit: AUTO lays the sensor width across the image's larger side; lens shifts are in units
    # of the fitted side
    fit = c["sensor_fit"]
    size = {"HORIZONTAL": w, "VERTICAL": h}.get(fit, max(w, h))
    f = c["lens"] / (c["sensor_height"] if fit == "VERTICAL" else c["sensor_width"]) * size
    m = np.asarray(c["matrix"], dtype=np.float64)
    r = m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0)  # the camera's scale does not change its view
    pose = np.eye(4)
    pose[:3, :3] = r @ np.diag([1.0, -1.0, -1.0])  # Blender camera axes (-z forward, +y up) -> OpenCV
    pose[:3, 3] = m[:3, 3]
    u, _, vt = np.linalg.svd(pose[:3, :3])
    pose[:3, :3] = u @ vt
    rig = StereoRig(
        width=w, height=h, fx=float(f), fy=float(f),
        cx=w / 2 - c["shift_x"] * size, cy=h / 2 + c["shift_y"] * size,
        baseline=float(rng.uniform(*cfg.camera.baseline)), pose=to_matrix(pose),
    )  # fmt: skip
    return rig, name


def _enclosed(geo: WorldGeometry, point: np.ndarray) -> bool:
    _, prim = geo.first_hit(point, _PROBE_DIRS)
    return bool((prim >= 0).sum() >= ENCLOSED * len(prim))


def _clear_eye(geo: WorldGeometry, eye: np.ndarray, target: np.ndarray, top: float) -> bool:
    t, prim = geo.first_hit(eye, _PROBE_DIRS)
    if (t < EYE_CLEARANCE).any():
        return False
    if _enclosed(geo, target) and (prim >= 0).sum() < ENCLOSED * len(prim):
        return False  # the objects stand in a room, the rig would not (most directions open to the sky)
    hit = prim >= 0
    if (np.einsum("ij,ij->i", geo.unit_normal[prim[hit]], _PROBE_DIRS[hit]) > 0).any():
        return False  # a back face seen first: inside a closed mesh, or behind a wall
    to = target - eye
    dist = float(np.linalg.norm(to))
    t, _ = geo.first_hit(eye, (to / dist)[None])
    if t[0] < dist - 0.05:
        return False
    t, _ = geo.first_hit(eye, np.array([[0.0, 0.0, -1.0]]))
    return bool(t[0] > eye[2] - top + 0.05)  # standing beside the support, not over it


def _table_side(rng, cfg, geo: WorldGeometry, sup: GeoSupport, centre: np.ndarray, radius: float) -> StereoRig | None:
    cam = cfg.camera
    target = np.array([*centre, sup.top + 0.06])
    tan_half = np.tan(np.deg2rad(np.mean(cam.hfov_deg)) / 2)
    for _ in range(60):
        dist = float(np.clip(radius / (rng.uniform(*cam.fill) * tan_half), *cam.distance))
        pitch = np.deg2rad(rng.uniform(*cam.pitch_deg))
        rise = float(np.clip(0.06 + dist * np.tan(pitch), *cam.height))
        az = rng.uniform(0, 2 * np.pi)
        eye = np.array([*(centre + dist * np.array([np.cos(az), np.sin(az)])), sup.top + rise])
        if not _clear_eye(geo, eye, target, sup.top):
            continue
        from clearstereo.scenes.layouts import _rig

        pose = np.asarray(look_at(eye, target))
        roll = np.deg2rad(rng.uniform(*cam.roll_deg))
        c, s = np.cos(roll), np.sin(roll)
        pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        return _rig(rng, cfg, to_matrix(pose))
    return None


def _proposer(cfg, geo: WorldGeometry, supports: list[GeoSupport], sup: GeoSupport | None, disc=None, view: StereoRig | None = None):
    """Proposals resting on a support: `sup` (inside `disc` (centre, radius) if given), or where a random ray of
    the left camera `view` meets any support."""
    from clearstereo.scenes.layouts import _bounds

    scale_lo, scale_hi = cfg.objects.scale

    def propose(rng, family, shape, vertices):
        s = float(rng.uniform(scale_lo, scale_hi))
        rot = fam.yaw(rng.uniform(0, 2 * np.pi))
        lo, hi = _bounds(vertices, rot, s)
        radius = float(np.linalg.norm((hi - lo)[:2]) / 2)
        on = sup
        if view is not None:
            m = 0.06
            pose = np.asarray(view.pose, dtype=np.float64)
            x, y = rng.uniform(m, 1 - m) * view.width, rng.uniform(m, 1 - m) * view.height
            d = pose[:3, :3] @ np.array([(x - view.cx) / view.fx, (y - view.cy) / view.fy, 1.0])
            t, prim = geo.first_hit(pose[:3, 3], d[None])
            if prim[0] < 0 or geo.unit_normal[prim[0], 2] <= UP_COS:
                return None
            p = pose[:3, 3] + t[0] * d
            on = next((q for q in supports if abs(p[2] - q.top) <= REST_TOL and (q.lo <= p[:2]).all() and (p[:2] <= q.hi).all()), None)
            if on is None:
                return None
            xy = p[:2]
        elif disc is not None:
            r, a = disc[1] * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi)
            xy = disc[0] + r * np.array([np.cos(a), np.sin(a)])
        else:
            xy = on.sample(rng)
        ring = np.linspace(0, 2 * np.pi, 12, endpoint=False)
        foot = np.vstack([xy, xy + (radius + 0.005) * np.column_stack([np.cos(ring), np.sin(ring)])])
        if not geo.rests(foot, on.top).all():
            return None
        offset = -(lo + hi) / 2
        pos = np.array([xy[0] + offset[0], xy[1] + offset[1], on.top - lo[2] + fam.TABLE_GAP])
        box_lo = np.array([xy[0] - radius, xy[1] - radius, on.top + fam.TABLE_GAP / 2])
        box_hi = np.array([xy[0] + radius, xy[1] + radius, on.top + fam.TABLE_GAP + (hi - lo)[2] + 0.003])
        if not geo.box_free(box_lo, box_hi):
            return None
        return np.array([xy[0], xy[1], on.top]), radius, np.asarray(trs(pos, rot, s))

    return propose


def _convert(b, cfg, world: BlendWorld) -> tuple[dict, list[str]]:
    """The file's triangles, materials, lights and world into the builder; returns the material records and
    what Mitsuba would not draw as Cycles renders it."""
    records, refusals = _materials(b, cfg, world)
    refusals += _lights(b, world)
    b.environment, env_refusals = _environment(world)
    refusals += env_refusals
    refusals += [f"object {n!r}: invisible to the camera only" for n in world.camera_invisible]
    refusals += [f"object {n!r}: a holdout" for n in world.holdout]
    return records, refusals


class _Discard:
    """Takes what _convert adds, for its refusals alone."""

    def __init__(self, library: dict):
        self.library, self.rng, self.materials, self.lights, self.environment = library, np.random.default_rng(0), {}, [], None

    def add(self, *args, **kwargs) -> None:
        pass


def mitsuba_refusals(cfg, library: dict) -> list[str]:
    """What of the config's .blend world the Mitsuba backend would not draw as Cycles renders it (the same for
    every sample): checked before anything is written."""
    return _convert(_Discard(library), cfg, read_blend(cfg.world.blend))[1]


def blend_rand(rng_cam, rng_obj, rng_light, cfg, b) -> StereoRig:
    from clearstereo.scenes.layouts import _place_objects

    world = read_blend(cfg.world.blend)
    records, refusals = _convert(b, cfg, world)
    geo = WorldGeometry(world)
    wc = cfg.world
    supports = find_supports(world, geo, wc.support_height, wc.support_area, wc.clearance)
    if not supports:
        raise SchemaError(
            f"{_where(cfg)}: no support surface found (upward faces {wc.support_height[0]}-{wc.support_height[1]} m high, "
            f"at least {wc.support_area} m^2, {wc.clearance} m free above); set scene.world.support_height/support_area"
        )
    families = cfg.objects.families
    glass = {f: w for f, w in families.items() if f in GLASS_FAMILIES and w > 0}
    placed: list = []
    camera_name = None
    if wc.cameras:
        rig, camera_name = _user_rig(rng_cam, cfg, world)
        seen = _proposer(cfg, geo, supports, None, view=rig)
        if glass:
            _place_objects(rng_obj, cfg, b, seen, count=cfg.objects.glass_count, families=glass, placed=placed)
    else:
        rig = None
        for _ in range(20):  # a cluster on a support, and a clear spot for the rig beside it
            sup = supports[0] if len(supports) == 1 or rng_obj.random() < 0.5 else supports[int(rng_obj.integers(len(supports)))]
            radius = float(rng_obj.uniform(*cfg.objects.cluster_radius))
            centre = sup.sample(rng_obj)
            ring = np.linspace(0, 2 * np.pi, 12, endpoint=False)
            room = np.vstack([centre, centre + MIN_ROOM * np.column_stack([np.cos(ring), np.sin(ring)])])
            if not geo.rests(room, sup.top).all():  # a glass finds no room there (a narrow sill, an edge)
                continue
            rig = _table_side(rng_cam, cfg, geo, sup, centre, radius)
            if rig is not None:
                break
        if rig is None:
            raise SchemaError(f"{_where(cfg)}: no clear spot for the stereo rig beside any support (tried 20 clusters)")
        if glass:
            _place_objects(
                rng_obj,
                cfg,
                b,
                _proposer(cfg, geo, supports, sup, disc=(centre, radius)),
                count=cfg.objects.glass_count,
                families=glass,
                placed=placed,
            )
        seen = _proposer(cfg, geo, supports, None, view=rig)
    lo, hi = cfg.objects.count
    rest = (max(lo - len(placed), 0), max(hi - len(placed), 0))
    if any(w > 0 for f, w in families.items() if f not in GLASS_FAMILIES):
        _place_objects(
            rng_obj, cfg, b, seen, count=rest, placed=placed, families={f: w for f, w in families.items() if f not in GLASS_FAMILIES}
        )
    b.info["exposure"] = cfg.camera.exposure
    b.info["world"] = {
        "file": world.path.name,
        "sha256": world.sha256,
        "unit_scale": world.unit_scale,
        "triangles": world.triangles,
        "supports": [{"top": round(s.top, 6), "area": round(s.area, 6)} for s in supports],
        "camera": camera_name,
        "objects_placed": len(placed),
        "materials": records,
        "mitsuba_refusals": refusals,
    }
    return rig


def check_world(cfg, library: dict[str, dict]) -> None:
    """The .blend reads, has triangles, every material is classified and every override names a known kind or
    template (SchemaError naming the file, material or field)."""
    from clearstereo.materials.spec import MATERIAL_KINDS
    from clearstereo.scenes.blendfile import BlendError

    if not cfg.world.blend:
        raise SchemaError("scene.world.blend: the blend layout needs a .blend file (--set scene.world.blend=PATH, or in the config)")
    for pattern, value in cfg.world.materials.items():
        if value not in MATERIAL_KINDS and value not in library:
            raise SchemaError(
                f"scene.world.materials.{pattern}: {value!r} is neither a material kind ({', '.join(MATERIAL_KINDS)}) nor a template"
            )
    try:
        world = read_blend(cfg.world.blend)
    except BlendError as e:
        raise SchemaError(f"scene.world.blend: {e}") from None
    for name in world.groups:
        try:
            blend_material(name, world.materials.get(name), cfg.world.materials, library, np.random.default_rng(0))
        except Unclassified as e:
            raise SchemaError(f"{_where(cfg)}: {e}; name it in scene.world.materials (a pattern -> a material kind or template)") from None
    for name in cfg.world.cameras:
        if name not in world.cameras:
            raise SchemaError(f"scene.world.cameras: {_where(cfg)} has no camera {name!r} (it has: {', '.join(world.cameras) or 'none'})")
