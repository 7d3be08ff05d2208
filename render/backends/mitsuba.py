"""Mitsuba 3 backend: the scene description as a Mitsuba scene dict, both views from one loaded scene."""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from clearstereo import seeds
from clearstereo.materials.spec import Material, Medium
from clearstereo.materials.surface_maps import alpha_image, material_maps, normal_image
from clearstereo.render.backends import (
    CLIP_FAR,
    CLIP_NEAR,
    MEDIUM_MAX_DEPTH,
    BackendUnavailable,
    MitsubaOptions,
    backend,
    path_depth,
    require_square_pixels,
    spot_up,
    view_seed,
    world_refusal,
)
from clearstereo.render.backends.environment import MITSUBA_COLUMN_SHIFT, environment_image
from clearstereo.render.backends.llvm import use_bundled_llvm
from clearstereo.render.backends.mitsuba_bsdfs import BSDFS, Inputs, rgb
from clearstereo.render.backends.mitsuba_lights import set_light_weights
from clearstereo.render.backends.mitsuba_media import enclosed_media_path
from clearstereo.render.backends.oidn import denoise, oidn_version, specular_guides
from clearstereo.scenes.description.scene import Light, Scene
from clearstereo.scenes.geometry.mesh import TriangleMesh
from clearstereo.schema import SchemaError

log = logging.getLogger("clearstereo.render")
# Mitsuba cameras look down +z with +x to the left and +y up; ours use OpenCV axes (x right, y down).
_CV_TO_MITSUBA = np.diag([-1.0, -1.0, 1.0, 1.0])


# RGB variants only: the scene translation writes RGB reflectances and reads 3-channel images.
SUPPORTED_VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb")
LLVM_MIN = (16,)  # LLVM 15 is found on Debian 12 but aborts the first render


def _llvm_usable(dr) -> tuple[bool, str]:
    if not dr.has_backend(dr.JitBackend.LLVM):
        return False, "no LLVM library was found"
    version = tuple(dr.detail.llvm_version())
    if version < LLVM_MIN:
        return False, f"LLVM {'.'.join(map(str, version))} was found, Mitsuba needs >= 16"
    return True, ""


def choose_variant(preferred: str | None = None) -> str:
    """The variant asked for, checked against what this machine runs; else cuda when a GPU is there, llvm when
    a usable LLVM (>= 16) is found, else scalar, with one warning line saying why and how to get llvm."""
    use_bundled_llvm()
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as e:
        raise BackendUnavailable(f"Mitsuba is not installed ({e}); run: pip install mitsuba drjit") from None
    llvm_ok, why = _llvm_usable(dr)
    if preferred:
        if preferred not in SUPPORTED_VARIANTS or preferred not in mi.variants():
            raise BackendUnavailable(f"--variant {preferred!r}: not supported (clearstereo renders RGB: {', '.join(SUPPORTED_VARIANTS)})")
        if preferred.startswith("cuda") and not dr.has_backend(dr.JitBackend.CUDA):
            raise BackendUnavailable(f"--variant {preferred}: no CUDA device is available here (use llvm_ad_rgb or scalar_rgb)")
        if preferred.startswith("llvm") and not llvm_ok:
            raise BackendUnavailable(f"--variant {preferred}: {why} (apt-get install libllvm19, or use scalar_rgb)")
        return preferred
    if dr.has_backend(dr.JitBackend.CUDA) and "cuda_ad_rgb" in mi.variants():
        return "cuda_ad_rgb"
    if llvm_ok and "llvm_ad_rgb" in mi.variants():
        return "llvm_ad_rgb"
    log.warning(
        "Mitsuba falls back to scalar_rgb because %s: about 3x slower than llvm_ad_rgb, and its images differ "
        "(not its ground truth); install LLVM >= 16 (apt-get install libllvm19, or on Python >= 3.12 pip install -e '.[llvm]') for llvm_ad_rgb",
        why,
    )
    return "scalar_rgb"


_REGISTERED: set[str] = set()  # variants our integrator is registered with (Mitsuba's registry is per variant)


def _mitsuba_columns(img: np.ndarray) -> np.ndarray:
    """Our (Blender-convention) lat-long image in Mitsuba's column convention."""
    return np.ascontiguousarray(np.roll(img, -int(round(MITSUBA_COLUMN_SHIFT * img.shape[1])), axis=1))


def multijitter_keeps(spp: int) -> bool:
    """Mitsuba's multijitter grid is isqrt(spp) columns of whole rows: other counts it rounds up (and warns)."""
    return spp % math.isqrt(spp) == 0


@backend("mitsuba")
class MitsubaBackend:
    name = "mitsuba"

    def __init__(self, options: MitsubaOptions | None = None):
        use_bundled_llvm()
        import mitsuba as mi

        options = options or MitsubaOptions()
        self.variant = choose_variant(options.variant)
        self.mi = mi
        self.inputs = Inputs(mi)  # what the BSDF handlers ask for: colours and roughness as Mitsuba values
        self._aux_integrator = None  # the guide pass of --denoise, made on first use
        self.spp = int(options.spp)
        self.max_depth = int(options.max_depth)
        self.rr_depth = int(options.rr_depth)
        self.denoise = bool(options.denoise)
        self.guide_spp = int(options.guide_spp)
        self.light_sampling = options.light_sampling
        # scalar variants would run a Python integrator once per sample in Python: Mitsuba's own volpath there
        self.media = "volpath" if self.variant.startswith("scalar") else options.media
        stratified = multijitter_keeps(self.spp) and (multijitter_keeps(self.guide_spp) or not self.denoise)
        self.sampler = options.sampler if stratified else "independent"  # the one applied, as info() records
        if self.denoise:
            try:
                import pyoidn  # noqa: F401
            except ImportError as e:
                raise BackendUnavailable(
                    f"--denoise needs Intel Open Image Denoise ({e}): pip install pyoidn (or pip install -e '.[denoise]')"
                ) from None
        self.timings: dict[str, float] = {}

    def _aux(self):
        if self._aux_integrator is None:
            if self.variant.startswith("scalar"):  # a Python integrator would run per sample in Python: first-hit guides
                self._aux_integrator = self.mi.load_dict({"type": "aov", "aovs": "albedo:albedo,nn:sh_normal"})
            else:
                self._aux_integrator = specular_guides(self.mi)
        return self._aux_integrator

    def _activate(self) -> None:
        """Mitsuba's variant is process-global: every entry point sets this instance's own before use, so two
        backends with different variants in one process do not change each other."""
        if self.mi.variant() != self.variant:
            self.mi.set_variant(self.variant)

    def info(self) -> dict:
        import drjit

        return {
            "backend": self.name,
            "mitsuba": self.mi.__version__,
            "drjit": drjit.__version__,
            "variant": self.variant,
            "spp": self.spp,
            "max_depth": self.max_depth,
            "medium_max_depth": MEDIUM_MAX_DEPTH,
            "rr_depth": self.rr_depth,
            "media": self.media,
            "light_sampling": self.light_sampling,
            "sampler": self.sampler,
            **({"denoise": "oidn", "oidn": oidn_version(), "guide_spp": self.guide_spp} if self.denoise else {"denoise": False}),
        }

    # -- scene translation -------------------------------------------------------------------------------------
    def bsdf(self, m: Material) -> dict:
        inner = BSDFS[m.kind](self.inputs, m)
        if m.kind == "dielectric":
            return self._bumped(m, inner)  # never two-sided: refraction needs to know inside from outside
        sided = {"type": "twosided", "bsdf": self._bumped(m, inner)}  # quads and open meshes are seen from both sides
        if m.alpha_map is not None:  # a cut-out: texel by texel as Cycles' Closest or Linear image lookup
            opacity = self.inputs.bitmap(alpha_image(m.alpha_map)[..., None])
            opacity["filter_type"] = "nearest" if m.alpha_map.filter == "nearest" else "bilinear"
            return {"type": "mask", "opacity": opacity, "bsdf": sided}
        if m.alpha < 1.0:  # Cycles' Principled alpha: a share of the rays pass straight through
            return {"type": "mask", "opacity": float(m.alpha), "bsdf": sided}
        return sided

    def _bumped(self, m: Material, bsdf: dict) -> dict:
        """The BSDF under the material's normal map (tangent space from the UVs, as Cycles' Normal Map node)."""
        if m.bump_map is None:
            return bsdf
        return {"type": "normalmap", "normalmap": self.inputs.bitmap(normal_image(m.bump_map)), "bsdf": bsdf}

    def light(self, light: Light) -> dict:
        if light.kind == "point":
            return {"type": "point", "position": list(light.position), "intensity": rgb(light.color)}
        direction = np.asarray(light.direction, np.float64) / np.linalg.norm(light.direction)
        if light.kind == "sun":
            return {"type": "directional", "direction": direction.tolist(), "irradiance": rgb(light.color)}
        pos = np.asarray(light.position, np.float64)
        up = list(spot_up(direction))
        return {
            "type": "spot",
            "to_world": self.mi.ScalarTransform4f().look_at(origin=pos.tolist(), target=(pos + direction).tolist(), up=up),
            "intensity": rgb(light.color),
            "cutoff_angle": float(light.cone_deg),
            "beam_width": float(light.cone_deg) * (1 - 1e-4),  # a hard edge, as Cycles' spot with blend 0
        }

    @staticmethod
    def medium(md: Medium) -> dict:
        # sigma_t = density; scattering = albedo * sigma_t, as the Cycles scatter + absorption pair. A density per
        # channel goes in as a colour in 0..1 times `scale` (Mitsuba bounds an RGB value to 0..1).
        top = max(md.density) if md.coloured else float(md.density)
        return {
            "type": "homogeneous",
            "albedo": rgb(md.albedo),
            "sigma_t": rgb([d / top for d in md.density]) if md.coloured else 1.0,
            "scale": top,
            "phase": {"type": "hg", "g": float(md.anisotropy)},
        }

    def _mesh(self, name: str, mesh: TriangleMesh, m: Material):
        mi = self.mi
        props = mi.Properties()
        props["bsdf"] = mi.load_dict(self.bsdf(m))
        if m.kind == "emitter":
            props["emitter"] = mi.load_dict({"type": "area", "radiance": rgb(m.color)})
        if m.medium is not None:
            props["interior"] = mi.load_dict(self.medium(m.medium))
        has_n, has_uv = mesh.normals is not None, mesh.uvs is not None
        out = mi.Mesh(name, len(mesh.vertices), len(mesh.faces), has_vertex_normals=has_n, has_vertex_texcoords=has_uv, props=props)
        params = mi.traverse(out)
        # Build each buffer with the variant's own array type (dr.llvm.Float, dr.scalar.ArrayXf, ...).
        buffers = {"vertex_positions": mesh.vertices.astype(np.float32), "faces": mesh.faces.astype(np.uint32)}
        if has_n:
            buffers["vertex_normals"] = mesh.normals.astype(np.float32)
        if has_uv:
            buffers["vertex_texcoords"] = mesh.uvs.astype(np.float32)
        for key, value in buffers.items():
            params[key] = type(params[key])(np.ascontiguousarray(value).ravel())
        params.update()
        return out

    def _sensor(self, scene: Scene, view: str) -> dict:
        rig = scene.rig
        require_square_pixels(rig, "Mitsuba")
        m = rig.camera_to_world(view) @ _CV_TO_MITSUBA
        return {
            "type": "perspective",
            "fov_axis": "x",
            "fov": math.degrees(2 * math.atan(rig.width / (2 * rig.fx))),
            # Offsets are fractions of the film size from its centre to the principal point.
            "principal_point_offset_x": 0.5 - rig.cx / rig.width,
            "principal_point_offset_y": 0.5 - rig.cy / rig.height,
            "near_clip": CLIP_NEAR,
            "far_clip": CLIP_FAR,
            "to_world": self.mi.ScalarTransform4f(m.tolist()),
            **({"sampler": {"type": "multijitter", "sample_count": self.spp}} if self.sampler == "multijitter" else {}),
            "film": {
                "type": "hdrfilm",
                "width": rig.width,
                "height": rig.height,
                "pixel_format": "rgb",
                "rfilter": {"type": "box"},
                "sample_border": False,
            },
        }

    def scene_dict(self, scene: Scene, meshes: list[TriangleMesh]) -> dict:
        world = scene.info.get("world", {})
        untranslated = world.get("untranslated", world.get("mitsuba_refusals", []))  # the old name: an older scene.json
        refusal = world_refusal("mitsuba", world.get("file", ""), untranslated)
        if refusal:  # a .blend world (scenes.worlds.blendroom) holding what its translation does not as Cycles renders it
            raise SchemaError(refusal)
        self._activate()
        # Media cost only where they are: path without them, else volpath or our path tracer with enclosed media.
        depth = path_depth(self.max_depth, scene.has_media)
        kind = "path" if not scene.has_media else "volpath" if self.media == "volpath" else self._enclosed_media()
        integrator = {"type": kind, "max_depth": depth, "rr_depth": self.rr_depth}
        d: dict = {"type": "scene", "integrator": integrator}
        for view in ("left", "right"):
            d[view] = self._sensor(scene, view)
        shown = [(k, obj, mesh) for k, (obj, mesh) in enumerate(zip(scene.objects, meshes)) if len(mesh.faces)]
        with material_maps(scene.materials[obj.material] for _, obj, _ in shown):
            try:
                for k, obj, mesh in shown:
                    d[f"obj{k:05d}"] = self._mesh(obj.name, mesh, scene.materials[obj.material])
            finally:
                self.inputs.forget()
        for k, light in enumerate(scene.lights):
            d[f"lamp{k:03d}"] = self.light(light)
        env = scene.environment
        if env.kind == "constant":
            radiance = np.asarray(env.color) * env.intensity
            if radiance.any():  # a black one would only take emitter samples (Mitsuba picks emitters uniformly)
                d["environment"] = {"type": "constant", "radiance": rgb(radiance)}
        else:
            d["environment"] = {
                "type": "envmap",
                "bitmap": self.mi.Bitmap(_mitsuba_columns(environment_image(env))),
                # Mitsuba envmaps are y-up; our world is z-up.
                "to_world": self.mi.ScalarTransform4f().rotate([1, 0, 0], 90),
            }
        return d

    def _enclosed_media(self) -> str:
        """The plugin name of render.backends.mitsuba_media's integrator, registered once per variant."""
        name = "clearstereo_enclosed_media"
        if self.variant not in _REGISTERED:
            cls = enclosed_media_path(self.mi)
            self.mi.register_integrator(name, lambda props: cls(props))
            _REGISTERED.add(self.variant)
        return name

    @staticmethod
    def kinds() -> tuple[str, ...]:
        """The material kinds this backend has a handler for (mitsuba_bsdfs.BSDFS)."""
        return tuple(BSDFS)

    def pixel_rays(self, scene: Scene, meshes: list[TriangleMesh], view: str):
        """(the loaded scene, its sensor's rays through the pixel centres of `view`, row by row)."""
        mi = self.mi
        ms = self.load(scene, meshes)
        sensor = {s.id(): s for s in ms.sensors()}[view]
        r = scene.rig
        jj, ii = np.meshgrid(np.arange(r.width), np.arange(r.height))
        uv = mi.Point2f(((jj.ravel() + 0.5) / r.width).astype(np.float32), ((ii.ravel() + 0.5) / r.height).astype(np.float32))
        return ms, sensor.sample_ray(0.0, 0.0, uv, mi.Point2f(0.5, 0.5))[0]

    def depth_pass(self, scene: Scene, meshes: list[TriangleMesh], view: str) -> np.ndarray:
        """Mitsuba's own planar depth at pixel centres, through its sensor and ray intersector; missed pixels 0."""
        ms, ray = self.pixel_rays(scene, meshes, view)
        r = scene.rig
        si = ms.ray_intersect(ray)
        p = np.array(si.p, dtype=np.float64)
        p = p.reshape(3, -1).T if p.shape[0] == 3 else p  # the vectorised variants give (3, N), scalar (N, 3)
        cam = r.camera_to_world(view)
        z = (p - cam[:3, 3]) @ cam[:3, 2]
        return np.where(np.array(si.is_valid()).ravel(), z, 0).reshape(r.height, r.width)

    def load(self, scene: Scene, meshes: list[TriangleMesh]):
        t0 = time.perf_counter()
        mscene = self.mi.load_dict(self.scene_dict(scene, meshes))
        t1 = time.perf_counter()
        if self.light_sampling == "contribution":
            set_light_weights(self.mi, mscene, {s.id(): s for s in mscene.sensors()}["left"])
        self.timings = {"scene_build_s": t1 - t0, "light_probe_s": time.perf_counter() - t1}
        return mscene

    def render(self, scene: Scene, meshes: list[TriangleMesh], seed: int = 0) -> dict[str, np.ndarray]:
        mscene = self.load(scene, meshes)  # loaded once, rendered from both sensors
        t1 = time.perf_counter()
        stages = {**self.timings, "trace_s": 0.0, "guides_s": 0.0, "denoise_s": 0.0}
        self._activate()
        index = {s.id(): i for i, s in enumerate(mscene.sensors())}
        out = {}
        for k, view in enumerate(("left", "right")):
            t = time.perf_counter()
            img = self.mi.render(mscene, sensor=index[view], spp=self.spp, seed=view_seed(seed, k) % 2**32)
            img = np.array(img, dtype=np.float32)[..., :3]
            stages["trace_s"] += time.perf_counter() - t
            if self.denoise:
                # The guides (albedo and shading normal, what OIDN is trained with) in their own cheap pass at
                # their own spp, so denoising costs the same at any spp.
                # its own seed stream: the right view's render seed would correlate the guides with that image
                t = time.perf_counter()
                aux = self.mi.render(
                    mscene, sensor=index[view], spp=self.guide_spp, seed=seeds.uint32(seed, k, seeds.GUIDES), integrator=self._aux()
                )
                aux = np.array(aux, dtype=np.float32)
                stages["guides_s"] += time.perf_counter() - t
                t = time.perf_counter()
                img = denoise(img, aux)
                stages["denoise_s"] += time.perf_counter() - t
            out[view] = img
        # render_views_s: everything after the scene is loaded (what the renderer itself costs)
        self.timings = {**stages, "render_views_s": time.perf_counter() - t1}
        return out
