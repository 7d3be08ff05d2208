"""The `blend` layout: a user's `.blend` (scene.world.blend) as the room, our objects on its supports.

The file's triangles become one object per material (shape kind `blend`, family `world`), classed by
`materials.blendmat`; its lights and world are converted for renderers other than Blender, which renders the
file itself, and what the translation does not hold as Cycles renders it is listed (`translation_refused`;
`scene.info.world.untranslated`, which a backend drawing the translation, not the file, refuses). Supports,
placement and the rig come from the geometry (`scenes.worlds.worldgeometry`); or the rig is one of the file's cameras
(`world.cameras`), the objects standing where it sees a support.
"""

from __future__ import annotations

import numpy as np

from clearstereo.materials.blendmat import EXACT, Unclassified, blend_material
from clearstereo.scenes.description.config import layout
from clearstereo.scenes.description.families import glass_families
from clearstereo.scenes.description.scene import Environment, Light, Shape, StereoRig, to_matrix, trs
from clearstereo.scenes.samplers.placement import place_objects
from clearstereo.scenes.samplers.validate import world_check
from clearstereo.scenes.worlds.blendfile import BlendWorld, read_blend
from clearstereo.scenes.worlds.worldgeometry import MIN_ROOM, disc_points, find_supports, support_proposer, table_side_rig, world_geometry
from clearstereo.schema import SchemaError


def _where(cfg) -> str:
    return f"scene.world.blend ({cfg.world.blend})"


def _materials(b, cfg, world: BlendWorld) -> tuple[dict, list[str]]:
    records, refusals = {}, []
    for name in world.groups:
        try:
            m, rec, refused = blend_material(name, world.materials.get(name), cfg.world.materials, b.library, b.rng)
        except Unclassified as e:
            raise SchemaError(f"{_where(cfg)}: {e}; name it in scene.world.materials (a pattern -> a material kind or template)") from None
        key = f"world_{len(b.materials):03d}"
        b.materials[key] = m
        params = {"path": str(world.path), "material": name, **({"uv_transform": rec["uv_transform"]} if "uv_transform" in rec else {})}
        b.add(f"world_{name}", "world", Shape("blend", params), trs(), material=key)
        records[name] = {"key": key, "triangles": len(world.groups[name].faces), **rec}
        if refused:
            refusals.append(f"material {name!r}: {'; '.join(refused)}")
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


def _camera(cfg, world: BlendWorld, name: str) -> dict:
    if name not in world.cameras:
        raise SchemaError(f"scene.world.cameras: {_where(cfg)} has no camera {name!r} (it has: {', '.join(world.cameras) or 'none'})")
    return world.cameras[name]


def _user_rig(rng, cfg, world: BlendWorld) -> tuple[StereoRig, str]:
    names = cfg.world.cameras
    name = names[int(rng.integers(len(names)))]
    c = _camera(cfg, world, name)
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


def translation_refused(cfg, library: dict) -> list[str]:
    """What of the config's .blend world its translation into our scene does not hold as Cycles renders it (the
    same for every sample), for backends that draw the translation: checked before anything is written."""
    return _convert(_Discard(library), cfg, read_blend(cfg.world.blend))[1]


def _supports(cfg, geo) -> list:
    wc = cfg.world
    supports = find_supports(geo, wc.support_height, wc.support_area, wc.clearance)
    if not supports:
        raise SchemaError(
            f"{_where(cfg)}: no support surface found (upward faces {wc.support_height[0]}-{wc.support_height[1]} m high, "
            f"at least {wc.support_area} m^2, {wc.clearance} m free above); set scene.world.support_height/support_area"
        )
    return supports


def _cluster_and_rig(rng_cam, rng_obj, cfg, geo, supports):
    """(support, cluster centre, radius, rig): a cluster with room for a glass, and a clear spot beside it."""
    for _ in range(20):
        sup = supports[0] if len(supports) == 1 or rng_obj.random() < 0.5 else supports[int(rng_obj.integers(len(supports)))]
        radius = float(rng_obj.uniform(*cfg.objects.cluster_radius))
        centre = sup.sample(rng_obj)
        if not geo.rests(disc_points(centre, MIN_ROOM), sup.top).all():  # a glass finds no room there (a narrow sill, an edge)
            continue
        rig = table_side_rig(rng_cam, cfg, geo, sup, centre, radius)
        if rig is not None:
            return sup, centre, radius, rig
    raise SchemaError(
        f"{_where(cfg)}: no clear spot for the stereo rig beside any support (tried 20 clusters): a spot is clear when "
        "every face seen from it shows its front, so walls, floor and ceiling must face into the room (in Blender: the "
        "Face Orientation overlay shows fronts blue; Mesh > Normals > Recalculate Inside on a closed room)"
    )


@layout("blend")
def blend_rand(rng_cam, rng_obj, rng_light, cfg, b) -> StereoRig:
    """Glass first (in the cluster the rig frames, or where the file's camera sees a support), then everything
    else the families weight where the left camera sees a support."""

    world = read_blend(cfg.world.blend)
    records, refusals = _convert(b, cfg, world)
    geo = world_geometry(world)
    supports = _supports(cfg, geo)
    families = cfg.objects.families
    glassy = glass_families()
    glass = {f: w for f, w in families.items() if f in glassy and w > 0}
    others = {f: w for f, w in families.items() if f not in glassy}
    camera_name = None
    if cfg.world.cameras:
        rig, camera_name = _user_rig(rng_cam, cfg, world)
        first = support_proposer(cfg, geo, supports, None, view=rig)
    else:
        sup, centre, radius, rig = _cluster_and_rig(rng_cam, rng_obj, cfg, geo, supports)
        first = support_proposer(cfg, geo, supports, sup, disc=(centre, radius))
    placed: list = []
    if glass:
        place_objects(rng_obj, cfg, b, first, count=cfg.objects.glass_count, families=glass, placed=placed)
    lo, hi = cfg.objects.count
    if any(w > 0 for w in others.values()):
        rest = (max(lo - len(placed), 0), max(hi - len(placed), 0))
        place_objects(rng_obj, cfg, b, support_proposer(cfg, geo, supports, None, view=rig), count=rest, placed=placed, families=others)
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
        "untranslated": refusals,  # what a backend drawing the translation refuses (render.backends.world_refusal)
    }
    return rig


@world_check("blend")
def check_world(cfg, library: dict[str, dict]) -> None:
    """The .blend reads, has triangles, every material is classified and every override names a known kind or
    template (SchemaError naming the file, material or field)."""
    from clearstereo.materials.spec import MATERIAL_KINDS
    from clearstereo.scenes.worlds.blendfile import BlendError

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
    _convert(_Discard(library), cfg, world)  # every material classified (or overridden)
    for name in cfg.world.cameras:
        _camera(cfg, world, name)
