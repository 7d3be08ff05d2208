"""The image renderers behind one interface, and the registry that builds them by name.

Each backend has a typed options class: an option it does not take is an error that names the backend and
the options it does take, never silently dropped (a recorded option must be an applied one).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar, Literal, Protocol

import numpy as np

from clearstereo.errors import UserError
from clearstereo.scenes.description.scene import Scene
from clearstereo.scenes.geometry.mesh import TriangleMesh

# Enough bounces for nested glass seen in a mirror: a glass behind a glass is 8 interfaces, x2 for a mirror.
DEFAULT_MAX_DEPTH = 32
# Scenes with a scattering medium: light scatters about a hundred times inside milk before it leaves, and
# cutting its paths at 32 bounces darkens it by a fifth (measured: 0.43 vs 0.55 converged, reached by 128).
MEDIUM_MAX_DEPTH = 128


# -- rules every backend follows, written once ---------------------------------------------------------------
# Both cameras clip here (metres): nearer than any surface a rig frames, farther than any room or sky.
CLIP_NEAR, CLIP_FAR = 1e-3, 1e5


def path_depth(max_depth: int, has_media: bool) -> int:
    """The bounce limit a scene renders with: `max_depth`, raised to MEDIUM_MAX_DEPTH where a medium is."""
    return max(max_depth, MEDIUM_MAX_DEPTH) if has_media else max_depth


def require_square_pixels(rig, backend: str) -> None:
    """Both renderers' cameras take one focal length (fx == fy)."""
    if abs(rig.fx - rig.fy) > 1e-9 * rig.fx:
        raise ValueError(f"rig: the {backend} backend needs square pixels (fx == fy)")


def spot_up(direction) -> tuple[float, float, float]:
    """The up vector that poses a lamp shining along `direction`: world z, or y for a lamp looking (nearly)
    straight up or down."""
    d = np.asarray(direction, np.float64)
    return (0.0, 0.0, 1.0) if abs(d[2]) < 0.9 * np.linalg.norm(d) else (0.0, 1.0, 0.0)


def view_seed(seed: int, view: int) -> int:
    """The sampler seed of view 0 (left) or 1 (right) of sample `seed`: the two views never share noise."""
    return int(seed) * 2 + view


class Backend(Protocol):
    name: str
    spp: int  # samples per pixel as applied (a preset's default or the one given)
    timings: dict[str, float]  # of the last render(): at least scene_build_s and render_views_s

    def render(self, scene: Scene, meshes: list[TriangleMesh], seed: int) -> dict[str, np.ndarray]:
        """Linear RGB float32 (H, W, 3) images for 'left' and 'right', from one scene build."""

    def info(self) -> dict:
        """Versions and the settings actually used, recorded in each sample's meta.json."""

    @staticmethod
    def kinds() -> tuple[str, ...]:
        """The material kinds it has a handler for: every one of materials.spec.MATERIAL_KINDS."""

    def depth_pass(self, scene: Scene, meshes: list[TriangleMesh], view: str) -> np.ndarray:
        """Its own planar depth at pixel centres (0 where the ray misses): equal to the ground truth's."""


class BackendUnavailable(UserError, RuntimeError):
    """A renderer is not installed or cannot run here; the message says how to get it."""


REMEDIES = {  # what the user can change in the file or the config, by the kind of thing refused
    "material": "name the material in scene.world.materials",
    "light": "give the light hard edges in Blender (point and spot radius 0, spot blend 0, sun angle 0; area lights "
    "square or rectangular and visible to the camera)",
    "object": "make the object visible to camera rays and not a holdout in Blender",
    "world": "give the world a Background of a constant colour or an equirectangular image",
}


def world_refusal(backend: str, blend_name: str, refused: list[str]) -> str | None:
    """The one line refusing a .blend world a backend would not draw as Cycles renders it: `refused` is what
    the world's translation does not hold (scenes.worlds.blendroom); None where the backend draws the file itself or
    nothing is refused. The remedy is that of the kind of thing refused first (a material, a light, an object,
    the world)."""
    if BACKENDS[backend][0].DRAWS_BLEND_ITSELF or not refused:
        return None
    more = f" (and {len(refused) - 1} more)" if len(refused) > 1 else ""
    remedy = REMEDIES.get(refused[0].split(" ", 1)[0].rstrip(":"), REMEDIES["material"])
    others = next(n for n, (cls, _) in BACKENDS.items() if cls.DRAWS_BLEND_ITSELF)
    return f"{blend_name}: the {backend.capitalize()} backend cannot draw {refused[0]}{more} as Cycles renders it; render it with --backend {others}, or {remedy}"


def _option(default, help: str):
    """A backend option; `help` becomes its `clearstereo render` flag's help (options every backend shares,
    spp, max_depth and denoise, have their own flags)."""
    return dataclasses.field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class MitsubaOptions:
    # What a dataset is pinned to as used, not as written (the renderer record): the automatic choice of
    # variant must stay the one its first samples took.
    PINNED: ClassVar[tuple[str, ...]] = ("variant",)
    # A .blend world is drawn from its translation into our scene description (scenes.worlds.blendroom): what that
    # does not hold as Cycles renders it is refused, before any sample (`world_refusal`).
    DRAWS_BLEND_ITSELF: ClassVar[bool] = False
    # What a preset brings where the dataset config leaves an option unset (preset_defaults). A closed room keeps
    # light bouncing: Russian roulette from the second bounce renders it about 2x faster, unbiased, with a little
    # more noise (bench/render_bench.py --preset room --rr-depth 5 2). Rooms (ours and a user's .blend) are
    # denoised where the denoiser is installed (the `denoise` extra). With lights picked by contribution
    # (mitsuba_lights) and stratified samples (a 2 x 4 grid), 8 denoised spp are as clean as the 16 of before on
    # glass, metal and matte pixels, and as consistent between the views (docs/speed.md).
    PRESET_DEFAULTS: ClassVar[dict] = {
        "room": {"spp": 8, "rr_depth": 2, "denoise": "if installed"},
        "blend": {"spp": 16, "rr_depth": 2, "denoise": "if installed"},
    }
    DENOISER: ClassVar[str | None] = "pyoidn"  # the module a preset's "if installed" looks for
    # Options added since a manifest could be written: absent from one, its samples were rendered with these (the
    # guides' spp, lights picked uniformly, Mitsuba's volpath for media, independent samples).
    BEFORE: ClassVar[dict] = {"guide_spp": 16, "light_sampling": "uniform", "media": "volpath", "sampler": "independent"}
    spp: int = 64
    max_depth: int = DEFAULT_MAX_DEPTH
    variant: str | None = _option(None, "Mitsuba variant (default: cuda, else llvm, else scalar)")
    # Path depth from which Russian roulette may end a path (Mitsuba's default 5). Unbiased either way; lower
    # is faster where light bounces long (a closed room: 2 renders it 1.9x faster) at a little more noise.
    rr_depth: int = _option(5, "Mitsuba: Russian roulette from this path depth (default: the preset's, room 2, else 5)")
    # Intel Open Image Denoise (pyoidn) on each view, fed with the albedo and shading-normal AOVs, the same
    # settings for both views (as Cycles' --denoise).
    denoise: bool = False
    # Samples per pixel of the denoiser's guide pass (albedo and normals): 4, a quarter of the 16 it was; with
    # it, the room's defaults denoise as cleanly as before (docs/speed.md).
    guide_spp: int = _option(4, "Mitsuba: samples per pixel of the denoiser's albedo/normal guides (default 4)")
    # Which light a light sample goes to: in proportion to what each contributes where the camera looks
    # (render.backends.mitsuba_lights; the same expected image, less noise where one light dominates), or
    # uniformly over the lights (Mitsuba's default).
    light_sampling: Literal["contribution", "uniform"] = _option(
        "contribution", "Mitsuba: lights sampled by their contribution to the view, or uniformly (default contribution)"
    )
    # Scenes with a medium: our path tracer with media where they are (render.backends.mitsuba_media, the
    # same expected image for media inside closed surfaces, 1.4x faster) or Mitsuba's volpath.
    media: Literal["enclosed", "volpath"] = _option("enclosed", "Mitsuba: integrator for scenes with media (default enclosed)")
    # Mitsuba's multijitter sampler (samples stratified over each pixel and each light, as cleanly at 9 spp as
    # independent samples at about 12) where its grid of isqrt(spp) columns holds spp and the guides' spp
    # (4, 8, 9, 12, 16, ...): it rounds other counts up (10 to 12). Else, or asked for, independent samples
    # (Mitsuba's default).
    sampler: Literal["multijitter", "independent"] = _option(
        "multijitter", "Mitsuba: multijitter (stratified) where it keeps spp (8, 9, 12, 16, ...), else independent (default multijitter)"
    )


@dataclass(frozen=True)
class BlenderOptions:
    PINNED: ClassVar[tuple[str, ...]] = ("device",)
    DRAWS_BLEND_ITSELF: ClassVar[bool] = True  # Cycles renders the file's own materials, lights and world
    # Rooms denoised with Cycles' own OIDN: 16 spp denoised is cleaner than 64 raw (docs/speed.md, "Clean images") at a
    # quarter of the time.
    PRESET_DEFAULTS: ClassVar[dict] = {"room": {"spp": 16, "denoise": True}, "blend": {"spp": 16, "denoise": True}}
    DENOISER: ClassVar[str | None] = None  # built into Cycles
    BEFORE: ClassVar[dict] = {}
    spp: int = 64
    max_depth: int = DEFAULT_MAX_DEPTH
    device: Literal["cpu", "cuda", "optix"] = _option("cpu", "Blender: Cycles device (default cpu)")
    denoise: bool = False  # OIDN
    adaptive: bool = _option(False, "Blender: adaptive sampling")
    threads: int | None = _option(None, "Blender: fixed CPU thread count (default: all cores)")


# name -> (options class, backend class): the options here (the CLI's flags and the config's fields need no
# renderer), the class registered by its module (@backend; the render package imports it), so this module
# names none of the modules that import it.
BACKENDS: dict[str, tuple[type, type | None]] = {
    "mitsuba": (MitsubaOptions, None),
    "blender": (BlenderOptions, None),
}


def backend(name: str):
    """Registers the decorated class as the backend `name` (whose options class BACKENDS holds)."""

    def register(cls):
        if name not in BACKENDS or BACKENDS[name][1] is not None:
            raise ValueError(f"backend {name!r}: {'registered twice' if name in BACKENDS else 'no options class in BACKENDS'}")
        BACKENDS[name] = (BACKENDS[name][0], cls)
        return cls

    return register


def preset_defaults(preset: str | None, backend: str | None) -> dict:
    """The options preset `preset` brings to backend `backend` where a config leaves them unset (its options
    class's PRESET_DEFAULTS), spp always (else the backend's own); "if installed" as written (see resolved)."""
    cls = BACKENDS[backend][0] if backend in BACKENDS else None
    spp = next(f.default for f in dataclasses.fields(cls or MitsubaOptions) if f.name == "spp")
    return {"spp": spp, **(cls.PRESET_DEFAULTS.get(preset, {}) if cls else {})}


def resolved(options: dict, backend: str) -> dict:
    """Options with a preset's denoise "if installed" made True or False by whether the backend's denoiser is."""
    import importlib.util

    if options.get("denoise") != "if installed":
        return options
    module = BACKENDS[backend][0].DENOISER
    return {**options, "denoise": module is not None and importlib.util.find_spec(module) is not None}


def option_type(name: str):
    """The type of backend option `name` (its Literal of choices), for the dataset config's field of that name."""
    return option_fields()[name][1]


def option_fields() -> dict[str, tuple[dataclasses.Field, object]]:
    """Every option some backend takes, by name: (its field, its type); the first backend's where several share one."""
    import typing

    out: dict[str, tuple[dataclasses.Field, object]] = {}
    for cls, _ in BACKENDS.values():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            out.setdefault(f.name, (f, hints[f.name]))
    return out


def pinned_options(name: str | None = None) -> tuple[str, ...]:
    """The options backend `name` pins a dataset to as used (its options class's PINNED); without a name, those
    of every backend, in registry order."""
    classes = [BACKENDS[name][0]] if name in BACKENDS else [] if name else [cls for cls, _ in BACKENDS.values()]
    return tuple(dict.fromkeys(o for cls in classes for o in cls.PINNED))


def backend_options(name: str, **options):
    """The typed options of backend `name`; raises on an unknown backend or an option it does not take."""
    if name not in BACKENDS:
        raise UserError(f"backend: unknown {name!r} (known: {', '.join(BACKENDS)})")
    cls = BACKENDS[name][0]
    known = [f.name for f in dataclasses.fields(cls)]
    extra = sorted(set(options) - set(known))
    if extra:
        raise UserError(f"backend {name!r} does not take option {extra[0]!r} (it takes: {', '.join(known)})")
    return cls(**options)


def make_backend(name: str, **options) -> Backend:
    opts = backend_options(name, **options)  # an unknown name or option is the user's error, said first
    return BACKENDS[name][1](opts)
