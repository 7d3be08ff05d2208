"""A Mitsuba integrator for scenes whose media are enclosed in surfaces (milk in a bottle, juice in a glass).

Mitsuba's `volpath` pays for media on every bounce of every pixel: its light samples are traced through media
by a loop of full intersections, also from a wall that no medium is near, so a room with one bottle of milk
renders 1.6x slower than with `path`. This integrator is Mitsuba's `path` on every surface (the same light
sampling, multiple importance sampling, Russian roulette and depth count) and adds free flights and phase
scattering only while a ray is inside a medium. Its estimate is the same as `volpath`'s for the scenes we make
(materials.spec.Medium: a medium fills a closed dielectric, and no light is inside one): a light sample from a
point inside a medium always meets the enclosing surface, which blocks it in `volpath` too, so it is not traced,
and a phase-sampled ray that reaches a light (through a smooth or rough surface) takes the whole of its
contribution, as after a specular bounce. A shadow ray from a surface is tested as in `path`, which is exact for
the same reason: one that enters a medium meets its enclosure before any light.
"""

from __future__ import annotations


def enclosed_media_path(mi):
    """The integrator class for the active variant (register with mi.register_integrator or instantiate)."""
    import drjit as dr

    class EnclosedMediaPath(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.max_depth = int(props.get("max_depth", 128))
            self.rr_depth = int(props.get("rr_depth", 5))

        @dr.syntax
        def sample(self, scene, sampler, ray, medium=None, active=True):
            import drjit as dr  # dr.syntax recompiles this body, which then sees globals but not closures
            import mitsuba as mi

            def mis(a, b):  # the power heuristic, as Mitsuba's integrators
                a2, b2 = dr.square(a), dr.square(b)
                return dr.detach(dr.select(a2 > 0, a2 / (a2 + b2), 0.0))

            ray = mi.Ray3f(ray)
            active = mi.Bool(active)
            medium = dr.zeros(mi.MediumPtr) if medium is None else mi.MediumPtr(medium)
            max_depth, rr_depth = mi.UInt32(self.max_depth), mi.UInt32(self.rr_depth)
            beta, L, eta = mi.Spectrum(1.0), mi.Spectrum(0.0), mi.Float(1.0)
            depth = mi.UInt32(0)
            prev = dr.zeros(mi.Interaction3f)  # the last vertex: a surface or a scattering point
            prev_pdf, prev_delta = mi.Float(1.0), mi.Bool(True)
            ctx = mi.BSDFContext()
            phase_ctx = mi.PhaseFunctionContext(sampler)
            # one colour channel drives the free-flight distances of a path (as volpath; ours are grey anyway)
            channel = mi.UInt32(dr.minimum(3.0 * sampler.next_1d(active), 2.0))

            while active:
                si = scene.ray_intersect(ray, ray_flags=mi.RayFlags.All, coherent=(depth == 0), active=active)

                # -- inside a medium: does the ray scatter before it reaches the surface?
                in_medium = active & (medium != None)  # noqa: E711 (a pointer array compared per lane)
                ray.maxt = dr.select(in_medium, si.t, ray.maxt)
                mei = medium.sample_interaction(ray, sampler.next_1d(in_medium), channel, in_medium)
                mei.t = dr.select(in_medium & (si.t < mei.t), dr.inf, mei.t)
                tr, pdf = medium.transmittance_eval_pdf(mei, si, in_medium)
                pdf_c = dr.select(channel == 0, pdf[0], dr.select(channel == 1, pdf[1], pdf[2]))
                beta = dr.select(in_medium, beta * dr.select(pdf_c > 0, tr / pdf_c, 0.0), beta)
                scatter = in_medium & mei.is_valid()
                beta = dr.select(scatter, beta * mei.sigma_s, beta)
                surface = active & ~scatter

                # -- a surface reached: what Mitsuba's path does
                ds = mi.DirectionSample3f(scene, si, prev)
                em_pdf = dr.select(prev_delta, 0.0, scene.pdf_emitter_direction(prev, ds, surface & ~prev_delta))
                emitted = ds.emitter.eval(si, surface & (prev_pdf > 0))
                L = dr.select(surface, L + beta * mis(prev_pdf, em_pdf) * emitted, L)

                next_surface = surface & si.is_valid() & (depth + 1 < max_depth)
                bsdf = si.bsdf(ray)
                lit = next_surface & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                ds_em, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(lit), True, lit)
                lit &= ds_em.pdf != 0
                b_val, b_pdf = bsdf.eval_pdf(ctx, si, si.to_local(ds_em.d), lit)
                mis_em = dr.select(ds_em.delta, 1.0, mis(ds_em.pdf, b_pdf))
                L = dr.select(lit, L + beta * mis_em * b_val * em_weight, L)
                bs, b_weight = bsdf.sample(ctx, si, sampler.next_1d(next_surface), sampler.next_2d(next_surface), next_surface)

                # -- a scattering point: a new direction from the phase function (no light sample, see above)
                next_scatter = scatter & (depth + 1 < max_depth)
                phase = mei.medium.phase_function()
                wo, ph_weight, ph_pdf = phase.sample(
                    phase_ctx, mei, sampler.next_1d(next_scatter), sampler.next_2d(next_scatter), next_scatter
                )
                next_scatter &= ph_pdf > 0

                surface_ray = si.spawn_ray(si.to_world(bs.wo))
                scatter_ray = mei.spawn_ray(wo)
                ray.o = dr.select(scatter, scatter_ray.o, surface_ray.o)
                ray.d = dr.select(scatter, scatter_ray.d, surface_ray.d)
                ray.maxt = dr.select(scatter, scatter_ray.maxt, surface_ray.maxt)
                ray.time = dr.select(scatter, scatter_ray.time, surface_ray.time)
                beta = dr.select(scatter, beta * ph_weight, beta * b_weight)
                eta = dr.select(scatter, eta, eta * bs.eta)
                prev.p = dr.select(scatter, mei.p, si.p)
                prev.n = dr.select(scatter, mi.Vector3f(0.0), si.n)
                prev.t = dr.select(scatter, mei.t, si.t)
                prev.time = si.time
                prev_pdf = dr.select(scatter, ph_pdf, bs.pdf)
                prev_delta = dr.select(scatter, True, mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta))
                # a ray through a surface takes the medium on its far side
                crossing = surface & si.is_medium_transition()
                medium = dr.select(crossing, si.target_medium(ray.d), medium)

                depth = dr.select(scatter | si.is_valid(), depth + 1, depth)
                beta_max = dr.max(beta)
                rr_prob = dr.minimum(beta_max * dr.square(eta), 0.95)
                rr = depth >= rr_depth
                beta = dr.select(rr, beta / rr_prob, beta)
                survives = sampler.next_1d() < rr_prob
                active = (next_surface | next_scatter) & (~rr | survives) & (beta_max != 0)
            return L, mi.Bool(True), []

    return EnclosedMediaPath
