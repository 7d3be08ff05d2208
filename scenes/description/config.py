"""Typed configuration of the procedural scene samplers (the built-in presets are in `scenes.description.presets`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

from clearstereo.scenes.description.families import FAMILIES

Range = tuple[float, float]
IntRange = tuple[int, int]


def _check_range(name: str, r, positive: bool = False) -> None:
    if r[1] < r[0]:
        raise ValueError(f"{name}: range [lo, hi] has hi < lo")
    if positive and r[0] <= 0:
        raise ValueError(f"{name}: expected positive values")


@dataclass
class SensorConfig:
    """A camera sensor's imperfections, drawn per scene and applied to each view independently (its own
    noise): shot noise (variance `shot` x signal, signal in the exposed linear image, 1 = white), read noise
    (standard deviation), a slight optical blur (Gaussian, pixels) and vignetting (relative fall-off at the
    image corners). Ground truth is untouched.

    With `cfa: rggb` the noise falls on a Bayer mosaic, one channel a photosite, before the white balance, and
    the image is demosaiced (`demosaic`), its chroma optionally smoothed (`chroma_denoise_px`, a Gaussian on the
    colour difference to luma) and, with `jpeg_quality`, written through a JPEG at a quality drawn from it
    (render.sensor). With `cfa: none` each RGB pixel gets its own noise (the model before the mosaic).

    `profiles` names camera profiles (scenes.description.presets.SENSOR_PROFILES: `tripod`, `phone_dim`) with
    weights: each scene draws one and takes its values instead of the fields here (`custom` names the fields
    here). One name: the whole dataset's camera; several: drawn per scene. The profile is recorded in meta.json."""

    enabled: bool = False
    shot: Range = (0.0005, 0.003)
    read: Range = (0.001, 0.004)
    blur_px: Range = (0.3, 0.7)
    vignetting: Range = (0.1, 0.3)
    # The exposure factor the sensor reaches at its base gain (ISO). A scene that meters to k times more
    # raises the gain k times, up to `max_gain`: fewer photons for the same output, shot-noise variance x k and
    # read noise x k (a dim room is noisier than a sunlit one; a camera on a tripod keeps its base gain, max_gain
    # 1, and exposes longer). None: `shot` and `read` as drawn, whatever the exposure.
    base_exposure: float | None = None
    max_gain: float = 16.0
    cfa: Literal["none", "rggb"] = "none"
    demosaic: Literal["bilinear", "malvar"] = "malvar"
    chroma_denoise_px: Range = (0.0, 0.0)
    jpeg_quality: IntRange | None = None  # libjpeg's 1-95, 4:2:0 chroma; None: no JPEG
    profiles: dict[str, float] = field(default_factory=dict)

    def __post_init__(self):
        from clearstereo.scenes.description.presets import SENSOR_PROFILES

        for name, weight in self.profiles.items():
            if name != "custom" and name not in SENSOR_PROFILES:
                known = ", ".join(["custom", *SENSOR_PROFILES])
                raise ValueError(f"camera.sensor.profiles: {name!r} is not a camera profile (expected one of {known})")
            if not weight >= 0:
                raise ValueError(f"camera.sensor.profiles.{name}: expected a weight >= 0, got {weight}")
        if self.profiles and not sum(self.profiles.values()) > 0:
            raise ValueError("camera.sensor.profiles: expected a weight > 0")
        if not self.max_gain >= 1:
            raise ValueError(f"camera.sensor.max_gain: expected >= 1 (the base gain), got {self.max_gain}")
        _check_range("camera.sensor.chroma_denoise_px", self.chroma_denoise_px)
        if self.chroma_denoise_px[0] < 0:
            raise ValueError(f"camera.sensor.chroma_denoise_px: expected values >= 0, got {list(self.chroma_denoise_px)}")
        if self.jpeg_quality is not None:
            _check_range("camera.sensor.jpeg_quality", self.jpeg_quality)
            if not (1 <= self.jpeg_quality[0] and self.jpeg_quality[1] <= 95):
                raise ValueError(f"camera.sensor.jpeg_quality: expected qualities 1-95, got {list(self.jpeg_quality)}")
        for name in ("shot", "read", "blur_px", "vignetting"):
            r = getattr(self, name)
            _check_range(f"camera.sensor.{name}", r)
            if r[0] < 0:
                raise ValueError(f"camera.sensor.{name}: expected values >= 0, got {list(r)}")
        if self.vignetting[1] >= 1:
            raise ValueError(f"camera.sensor.vignetting: expected < 1, got {list(self.vignetting)}")
        if self.base_exposure is not None and not self.base_exposure > 0:
            raise ValueError(f"camera.sensor.base_exposure: expected a positive exposure factor, got {self.base_exposure}")


@dataclass
class CameraConfig:
    baseline: Range = (0.05, 0.12)  # metres
    hfov_deg: Range = (50.0, 70.0)  # horizontal field of view; fx = width / (2 tan(hfov / 2))
    distance: Range = (0.55, 1.0)  # tabletop: eye to look-at point
    elevation_deg: Range = (15.0, 45.0)  # tabletop: above the table plane
    azimuth_deg: Range = (-35.0, 35.0)  # tabletop: around the table's vertical axis
    roll_deg: Range = (-5.0, 5.0)  # room: a hand-held rig's roll about its viewing axis
    # Room: "table_side" puts the rig beside the support at the objects' cluster, as Booster's rig stood
    # (0.3-1.2 m away, `height` above the support top, pitched down by `pitch_deg`, the cluster filling `fill`
    # of the image width); "far" is the older view of the whole support from `distance` / `elevation_deg`.
    rig: Literal["table_side", "far"] = "far"
    height: Range = (0.1, 0.6)  # room table_side: eye above the support top, metres
    pitch_deg: Range = (5.0, 40.0)  # room table_side: looking down by this much
    fill: Range = (0.5, 0.9)  # room table_side: share of the image width the objects' cluster spans
    # Image scale before the sRGB encoding: a number (a plain factor on the renderer's linear radiance: 1 = as
    # rendered, 2 = one stop brighter; a warning says when it clips or crushes most of the frame); "auto" (per scene, from the left view: the 99th
    # percentile of its brightest channel maps to 0.9, exposed for the highlights); or "metered" (what a
    # camera's automatic metering chooses: the centre-weighted mean of the left view's linear luminance brought
    # to mid-grey, 0.18, then shifted by an offset in EV drawn per scene from `exposure_ev`). Both views get the
    # same factor.
    exposure: float | Literal["auto", "metered"] = 1.0
    exposure_ev: Range = (-1.5, 0.5)
    # Further illuminations (--illuminations): "scene" develops them with set-up 0's exposure and white
    # balance (one metering, so a dimmer set-up looks dimmer), "each_setup" meters each anew (as before).
    meter: Literal["scene", "each_setup"] = "each_setup"
    # What the camera does to the light it records (render.camera): white balance ("grey_world": the left
    # view's mean is made neutral; "lights": the scene's lights' mean colour is), the tone curve ("srgb": clip
    # and encode; "filmic": a camera-like shoulder that rolls highlights off instead of clipping), and an
    # optional sensor model (off unless sensor.enabled).
    white_balance: Literal["none", "grey_world", "lights"] = "none"
    tone: Literal["srgb", "filmic"] = "srgb"
    sensor: SensorConfig = field(default_factory=lambda: SensorConfig())

    def __post_init__(self):
        _check_range("camera.baseline", self.baseline, positive=True)
        _check_range("camera.hfov_deg", self.hfov_deg, positive=True)
        if self.hfov_deg[1] >= 170:
            raise ValueError("camera.hfov_deg: expected < 170 degrees")
        _check_range("camera.distance", self.distance, positive=True)
        _check_range("camera.height", self.height, positive=True)
        _check_range("camera.pitch_deg", self.pitch_deg)
        _check_range("camera.fill", self.fill, positive=True)
        _check_range("camera.exposure_ev", self.exposure_ev)
        if not (-89 < self.pitch_deg[0] and self.pitch_deg[1] < 89):
            raise ValueError(f"camera.pitch_deg: expected -89..89 degrees, got {list(self.pitch_deg)}")
        if self.fill[1] > 1.0:
            raise ValueError(f"camera.fill: expected shares in (0, 1], got {list(self.fill)}")


@dataclass
class ObjectConfig:
    count: IntRange = (3, 7)
    # Relative weights of the object families.
    families: dict[str, float] = field(
        default_factory=lambda: {"glassware": 3.0, "primitive": 2.0, "pane": 0.6, "mirror": 0.6, "mesh": 0.0}
    )
    mesh_dir: str | None = None  # OBJ/PLY/GLB/STL files for the "mesh" family (shapes only; our materials)
    asset_dir: str | None = None  # glTF/GLB files for the "asset" family (with their own materials)
    scale: Range = (1.0, 1.0)  # extra size factor (flying layouts use metres-sized objects)
    occluder_prob: float = 0.0  # room: chance of an object between the camera and the scene
    glass_door_prob: float = 0.0  # room: chance of a glass door or shower screen between the camera and the scene
    filled_prob: float = 0.6  # chance that a container holds a liquid
    capped_prob: float = 0.5  # chance that a bottle or jar is capped
    labelled_prob: float = 0.4  # chance that a bottle or jar carries a printed label
    layered_prob: float = 0.0  # chance that a filled container holds a floating liquid on its liquid (oil on water)
    droplet_prob: float = 0.0  # chance that a shaped glass vessel carries water droplets on its outside (geometry)
    cluster_radius: Range = (0.12, 0.3)  # room table_side: the main objects stand within this radius of one point
    glass_count: IntRange = (0, 0)  # room: of the main objects, this many containers or glassware placed first

    def __post_init__(self):
        if self.count[0] < 0 or self.count[1] < self.count[0]:
            raise ValueError("objects.count: expected 0 <= lo <= hi")
        if self.glass_count[0] < 0 or self.glass_count[1] < self.glass_count[0]:
            raise ValueError("objects.glass_count: expected 0 <= lo <= hi")
        _check_range("objects.cluster_radius", self.cluster_radius, positive=True)
        for name in ("occluder_prob", "glass_door_prob", "filled_prob", "capped_prob", "labelled_prob", "layered_prob", "droplet_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"objects.{name}: expected a probability in 0..1, got {getattr(self, name)}")
        known = FAMILIES
        for k, w in self.families.items():
            if k not in known:
                raise ValueError(f"objects.families.{k}: unknown family (expected one of: {', '.join(sorted(known))})")
            if w < 0:
                raise ValueError(f"objects.families.{k}: weight must be >= 0")
        if not any(w > 0 for w in self.families.values()) and self.count[1] > 0:
            raise ValueError("objects.families: at least one weight must be > 0")
        for name, family in FAMILIES.items():
            if family.folder and self.families.get(name, 0) > 0 and not getattr(self, family.folder):
                raise ValueError(f"objects.{family.folder}: required when the {name!r} family has a weight")


@dataclass
class MaterialConfig:
    """Weights of material templates (by name, see materials/builtin.yaml) for each role."""

    library: list[str] = field(default_factory=list)  # extra YAML template files
    glass: dict[str, float] = field(
        default_factory=lambda: {"clear_glass": 3.0, "tinted_glass": 1.0, "crystal": 0.5, "frosted_glass": 0.5, "water": 0.3}
    )
    clutter: dict[str, float] = field(
        default_factory=lambda: {
            "matte_textured": 2.0,
            "matte": 1.0,
            "glossy_plastic": 1.0,
            "glossy_textured": 1.0,
            "brushed_metal": 1.0,
            "mirror": 0.3,
            "clear_glass": 1.0,
        }
    )
    mirror: dict[str, float] = field(default_factory=lambda: {"mirror": 1.0})
    background: dict[str, float] = field(default_factory=lambda: {"background": 1.0})
    # Parts of compound objects (scenes.samplers.vessels) and the room's structure.
    vessel: dict[str, float] = field(
        default_factory=lambda: {"clear_glass": 3.0, "tinted_glass": 1.0, "crystal": 0.5, "frosted_glass": 0.5, "pet_plastic": 0.5}
    )
    # Solid glass (blocks, prisms, paperweights, marbles, lenses) and clear plastic (scenes.samplers.shaped).
    solid: dict[str, float] = field(default_factory=lambda: {"clear_glass": 3.0, "crystal": 1.0, "tinted_glass": 0.5, "acrylic": 0.5})
    plastic: dict[str, float] = field(default_factory=lambda: {"pet_plastic": 2.0, "acrylic": 1.0, "disposable_plastic": 1.0})
    liquid: dict[str, float] = field(default_factory=lambda: {"water": 3.0, "juice": 1.0, "oil": 0.5, "wine": 1.0})
    floating: dict[str, float] = field(default_factory=lambda: {"oil": 1.0})  # a clear liquid on another one
    droplet: dict[str, float] = field(default_factory=lambda: {"water": 1.0})  # drops on a glass's outside
    cap: dict[str, float] = field(default_factory=lambda: {"cap_plastic": 2.0, "brushed_metal": 1.0})
    label: dict[str, float] = field(default_factory=lambda: {"label": 1.0})
    ceramic: dict[str, float] = field(default_factory=lambda: {"ceramic": 1.0})
    kitchenware: dict[str, float] = field(default_factory=lambda: {"stainless": 2.0, "brushed_metal": 1.0})
    # Everyday things (scenes.samplers.everyday); fruit, leaves and soil take templates named after them.
    grip: dict[str, float] = field(default_factory=lambda: {"black_plastic": 1.0})  # a pan's handle
    book_cover: dict[str, float] = field(default_factory=lambda: {"book_cover": 1.0})
    book_pages: dict[str, float] = field(default_factory=lambda: {"book_pages": 1.0})
    carton: dict[str, float] = field(default_factory=lambda: {"carton": 1.0})
    pot: dict[str, float] = field(default_factory=lambda: {"terracotta": 2.0, "ceramic": 1.0})
    towel: dict[str, float] = field(default_factory=lambda: {"towel": 1.0})
    floor: dict[str, float] = field(default_factory=lambda: {"wood_floor": 2.0, "tiles": 1.0, "stone": 1.0})
    # Walls mostly white, grey, beige or pale; a saturated paint (painted_bold) is rare.
    wall: dict[str, float] = field(
        default_factory=lambda: {"plaster": 3.0, "painted": 1.5, "painted_bold": 0.1, "brick": 0.2, "tiles": 0.3}
    )
    ceiling: dict[str, float] = field(default_factory=lambda: {"ceiling_white": 1.0})
    furniture: dict[str, float] = field(
        default_factory=lambda: {"wood": 3.0, "laminate": 1.0, "melamine": 0.7, "marble": 0.4, "stone": 0.3}
    )
    window: dict[str, float] = field(default_factory=lambda: {"window_glass": 1.0})
    screen: dict[str, float] = field(
        default_factory=lambda: {"window_glass": 1.0, "smudged_glass": 1.0, "ripple_glass": 1.0, "frosted_glass": 0.5}
    )  # glass doors and shower screens
    # Marks a camera sees on glass and clear plastic (materials.surface_maps.GLASS_MARKS): with this probability
    # an object's material gets one, drawn by these weights, as roughness over its surface (the labels unchanged).
    marks_prob: float = 0.0
    marks: dict[str, float] = field(
        default_factory=lambda: {
            "smudged": 1.0,
            "fingerprints": 1.0,
            "dust": 1.0,
            "water_spots": 0.7,
            "etched_band": 0.3,
            "frosted_heart": 0.2,
            "etched_logo": 0.3,
        }
    )
    # A folder of the user's photo textures (PNG/JPEG): with probability photo_share a floor, wall, furniture,
    # background or clutter material is a diffuse surface with one of them (picked at random, in scene.json).
    texture_dir: str | None = None
    photo_share: float = 0.5
    # Texture resolutions fitted to the view (scenes.geometry.texel): no texel larger than a pixel of the scene's camera
    # at this image width, at the nearest distance (from 0.3 m) a surface comes to the camera. "auto": 4/3 of
    # the render width (a texel at most 3/4 of a rendered pixel), so small renders get small textures. None
    # keeps the templates' resolutions.
    texel_width: int | Literal["auto"] | None = None

    def __post_init__(self):
        if not 0.0 <= self.photo_share <= 1.0:
            raise ValueError(f"materials.photo_share: expected 0..1, got {self.photo_share}")
        if not 0.0 <= self.marks_prob <= 1.0:
            raise ValueError(f"materials.marks_prob: expected a probability in 0..1, got {self.marks_prob}")
        from clearstereo.materials.spec import GLASS_MARKS

        for k, w in self.marks.items():
            if k not in GLASS_MARKS:
                raise ValueError(f"materials.marks.{k}: unknown mark (expected one of: {', '.join(GLASS_MARKS)})")
            if w < 0:
                raise ValueError(f"materials.marks.{k}: weight must be >= 0")
        if self.marks_prob > 0 and not any(w > 0 for w in self.marks.values()):
            raise ValueError("materials.marks: at least one weight must be > 0 while marks_prob > 0")
        if isinstance(self.texel_width, int) and not 8 <= self.texel_width <= 16384:
            raise ValueError(f"materials.texel_width: expected 8..16384 pixels, got {self.texel_width}")

    ROLES = (
        "glass",
        "vessel",
        "solid",
        "plastic",
        "clutter",
        "mirror",
        "background",
        "liquid",
        "floating",
        "droplet",
        "cap",
        "label",
        "ceramic",
        "kitchenware",
        "grip",
        "book_cover",
        "book_pages",
        "carton",
        "pot",
        "towel",
        "floor",
        "wall",
        "ceiling",
        "furniture",
        "window",
        "screen",
    )


@dataclass
class LightConfig:
    environment_intensity: Range = (0.5, 1.3)  # the sky's, or an environment map's strength
    area_lights: IntRange = (1, 2)
    area_radiance: Range = (3.0, 8.0)
    # A folder of equirectangular HDR maps (.exr/.hdr, Blender's convention): each scene picks one, turned by
    # a random angle about z, instead of the procedural sky. The file used is recorded in scene.json.
    environment_dir: str | None = None
    # Indoor lights (the room preset): point or spot lamps under the ceiling, and colour temperatures (a black
    # body's colour) for them and the area lights; None keeps the lights white.
    lamps: IntRange = (0, 0)
    lamp_intensity: Range = (1.0, 4.0)  # radiant intensity, W/sr
    spot_share: float = 0.5  # chance a lamp is a spot aimed at the objects
    temperature_k: Range | None = None
    # Chance of a sun (a parallel light; in a room, through an open window or a missing ceiling) and a sky
    # around it, when no environment_dir is given; its irradiance in W/m^2 (the sky's radiance is about
    # environment_intensity). Any layout takes it; the room preset sets 0.6.
    sun: float = 0.0
    sun_irradiance: Range = (4.0, 12.0)
    # A dominant light (the room): with probability `key`, a lamp or spot beside the table, from the side,
    # `key_ratio` times the other lights' irradiance at the objects (scenes.samplers.lights.key_light), so that they
    # cast shadows on their support; `key_distance` (horizontal) and `key_height` (above the support) in metres.
    key: float = 0.0
    key_ratio: Range = (3.0, 8.0)
    key_distance: Range = (0.8, 1.8)
    key_height: Range = (0.5, 1.4)
    # Lamps with a size (scenes.samplers.fixtures): the radius in metres of a lamp's bulb or of the disc in a
    # spot's shade, for the room's lamps and for its key light; None keeps them points (knife-edged shadows).
    # A key light of radius r at distance d casts a penumbra about 2 r h / d wide behind an edge h above its
    # support: 0.02-0.12 m gives millimetres to centimetres at the objects.
    lamp_radius: Range | None = None
    key_radius: Range | None = None

    def __post_init__(self):
        if self.lamps[0] < 0 or self.lamps[1] < self.lamps[0]:
            raise ValueError("lights.lamps: expected 0 <= lo <= hi")
        _check_range("lights.lamp_intensity", self.lamp_intensity, positive=True)
        _check_range("lights.sun_irradiance", self.sun_irradiance, positive=True)
        if self.temperature_k is not None:
            _check_range("lights.temperature_k", self.temperature_k, positive=True)
            if not (1000 <= self.temperature_k[0] and self.temperature_k[1] <= 40000):
                raise ValueError("lights.temperature_k: expected kelvin in 1000..40000")
        for name in ("key_ratio", "key_distance", "key_height"):
            _check_range(f"lights.{name}", getattr(self, name), positive=True)
        for name in ("lamp_radius", "key_radius"):
            radius = getattr(self, name)
            if radius is not None:
                _check_range(f"lights.{name}", radius, positive=True)
                if radius[1] > 0.5:
                    raise ValueError(f"lights.{name}: expected a radius in metres of at most 0.5, got {radius[1]}")
        for name in ("spot_share", "sun", "key"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"lights.{name}: expected a probability in 0..1, got {getattr(self, name)}")


@dataclass
class WorldConfig:
    """A user's .blend as the world (the `blend` layout, scenes.worlds.blendroom). `materials` overrides the class
    worked out from a material's node tree: fnmatch patterns of material names -> a material kind (diffuse,
    plastic, conductor, dielectric, emitter) or a template of the library. `cameras`: the file's cameras to
    take as left views (one per sample, drawn), instead of rigs placed beside a support. Supports: upward
    faces `support_height` metres high (world z), at least `support_area` square metres, `clearance` free above."""

    blend: str | None = None
    materials: dict[str, str] = field(default_factory=dict)
    cameras: list[str] = field(default_factory=list)
    support_height: Range = (0.3, 1.5)
    support_area: float = 0.04
    clearance: float = 0.25

    def __post_init__(self):
        _check_range("world.support_height", self.support_height)
        if not self.support_area > 0 or not self.clearance > 0:
            raise ValueError("world.support_area/clearance: expected positive values")
        from clearstereo.materials.spec import MATERIAL_KINDS

        for pattern, value in self.materials.items():
            if not isinstance(value, str) or not value:
                raise ValueError(f"world.materials.{pattern}: expected a material kind ({', '.join(MATERIAL_KINDS)}) or template name")


@dataclass
class RoomConfig:
    """The `room` layout's shell and furniture: its size and how often each element is there."""

    width: Range = (3.0, 5.0)  # metres along x (the back wall's length)
    depth: Range = (3.0, 4.5)
    height: Range = (2.4, 2.9)
    ceiling_prob: float = 0.75  # else open to the sky (sunlight comes in)
    window_prob: float = 0.7  # a window in the back wall
    glazed_prob: float = 0.6  # the window has a glass pane (else an opening that lets the sun in)
    counter_prob: float = 0.6  # a counter along a side wall (kept only where it clears the table)
    shelf_prob: float = 0.5  # a shelf board on the back wall
    wall_mirror_prob: float = 0.3  # a mirror on the side wall without the counter
    other_support_prob: float = 0.3  # the main objects stand on the counter or shelf instead of the table
    other_support_count: IntRange = (0, 3)  # objects on each support that is not the main one

    def __post_init__(self):
        for name, least in (("width", 2.5), ("depth", 2.5), ("height", 2.4)):  # the table, counter and window fit
            _check_range(f"room.{name}", getattr(self, name), positive=True)
            if getattr(self, name)[0] < least:
                raise ValueError(f"room.{name}: expected at least {least} m, got {getattr(self, name)[0]}")
        for name in ("ceiling_prob", "window_prob", "glazed_prob", "counter_prob", "shelf_prob", "wall_mirror_prob", "other_support_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"room.{name}: expected a probability in 0..1, got {getattr(self, name)}")
        if self.other_support_count[0] < 0 or self.other_support_count[1] < self.other_support_count[0]:
            raise ValueError("room.other_support_count: expected 0 <= lo <= hi")


# The scene fields that name a user's folder or file (mirrored into a dataset, resolved against the folder of
# the config file that names them): the textures' and environment maps' folders, every family's `folder`
# (objects.<folder>, from the registry: a new folder family is mirrored and resolved as these are) and the world.
OTHER_USER_FOLDERS = ("materials.texture_dir", "lights.environment_dir")
USER_FILES = ("world.blend",)


def user_folders() -> tuple[str, ...]:
    return OTHER_USER_FOLDERS + tuple(dict.fromkeys(f"objects.{f.folder}" for f in FAMILIES.values() if f.folder))


# Every layout by name; its sampler of a whole scene `(rng_cam, rng_obj, rng_light, cfg, builder) -> StereoRig`
# stands above the description and registers itself here (@layout above it; the scenes package imports it), so
# the description names no module above it.
LAYOUTS = ("tabletop", "flying", "tiny", "room", "blend")
LAYOUT_SAMPLERS: dict[str, Callable] = {}


def layout(name: str) -> Callable:
    """Registers the decorated function as the sampler of layout `name` (one of LAYOUTS)."""

    def register(sampler: Callable) -> Callable:
        if name not in LAYOUTS or name in LAYOUT_SAMPLERS:
            raise ValueError(f"layout {name!r}: {'registered twice' if name in LAYOUTS else 'not one of ' + ', '.join(LAYOUTS)}")
        LAYOUT_SAMPLERS[name] = sampler
        return sampler

    return register


@dataclass
class SceneConfig:
    layout: Literal[tuple(LAYOUTS)] = "tabletop"  # the registry's names
    width: int = 480
    height: int = 270
    camera: CameraConfig = field(default_factory=CameraConfig)
    objects: ObjectConfig = field(default_factory=ObjectConfig)
    materials: MaterialConfig = field(default_factory=MaterialConfig)
    lights: LightConfig = field(default_factory=LightConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    room: RoomConfig = field(default_factory=RoomConfig)  # the room layout only

    def __post_init__(self):
        if self.width < 8 or self.height < 8:
            raise ValueError("width/height: expected at least 8 pixels")
