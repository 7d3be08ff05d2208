"""Mitsuba's views denoised with Intel Open Image Denoise (pyoidn): the guide pass OIDN is trained with
(albedo and normals of the first non-specular surface, through mirrors and glass) and the filter."""

from __future__ import annotations

import numpy as np


def oidn_version() -> str:
    from importlib import metadata

    return metadata.version("pyoidn")


def denoise(img: np.ndarray, aux: np.ndarray) -> np.ndarray:
    """OIDN's RT filter: HDR colour (H, W, 3), guided by albedo in [0, 1] and normals in [-1, 1] (H, W, 6)."""
    import pyoidn

    color = np.ascontiguousarray(np.maximum(img, 0.0))
    albedo = np.ascontiguousarray(np.clip(aux[..., 0:3], 0.0, 1.0))
    normal = np.ascontiguousarray(np.clip(np.nan_to_num(aux[..., 3:6]), -1.0, 1.0))
    return np.asarray(pyoidn.denoise(color, albedo, normal, hdr=True, quality="high"), dtype=np.float32)


GUIDE_DEPTH = 8  # specular interfaces a guide ray follows (a glass behind a glass is 4)


def specular_guides(mi):
    """The guides OIDN is trained with: albedo and shading normal of the first non-specular surface along each
    camera ray, followed through mirrors and smooth glass (refraction taken, reflection where it is total) and
    weighted by what those surfaces pass; a miss gives the environment's colour (clamped) and a zero normal.
    First-hit guides show glass as a flat pane, and the denoiser then smooths away what is seen through it."""
    import drjit as dr

    class SpecularGuides(mi.SamplingIntegrator):
        def aov_names(self):
            return ["nx", "ny", "nz"]

        @dr.syntax
        def sample(self, scene, sampler, ray, medium=None, active=True):
            import drjit as dr  # dr.syntax recompiles this body, which then sees globals but not closures
            import mitsuba as mi

            ray = mi.Ray3f(ray)
            active = mi.Bool(active)
            weight, albedo, normal = mi.Spectrum(1.0), mi.Spectrum(0.0), mi.Vector3f(0.0)
            depth = mi.UInt32(0)
            ctx = mi.BSDFContext()
            env = scene.environment()
            while active:
                si = scene.ray_intersect(ray, active)
                miss = active & ~si.is_valid()
                if env is not None:
                    albedo = dr.select(miss, weight * dr.clip(env.eval(si, miss), 0.0, 1.0), albedo)
                active &= si.is_valid()
                bsdf = si.bsdf(ray)
                delta = mi.has_flag(bsdf.flags(), mi.BSDFFlags.Delta)
                stop = active & (~delta | (depth + 1 >= GUIDE_DEPTH))
                albedo = dr.select(stop, weight * bsdf.eval_diffuse_reflectance(si, stop), albedo)
                normal = dr.select(stop, si.sh_frame.n, normal)
                active &= ~stop
                # sample1 = 1: a smooth dielectric refracts unless the reflection is total; mirrors reflect
                bs, w = bsdf.sample(ctx, si, mi.Float(1.0), mi.Point2f(0.5, 0.5), active)
                weight = dr.select(active, weight * w, weight)
                active &= dr.any(w > 0)
                ray = si.spawn_ray(si.to_world(bs.wo))
                depth += 1
            return albedo, mi.Bool(True), [normal.x, normal.y, normal.z]

    return SpecularGuides(mi.Properties())
