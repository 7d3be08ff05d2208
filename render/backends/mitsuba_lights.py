"""Which light a Mitsuba light sample goes to: in proportion to what each light gives where the camera looks.

Mitsuba picks the light of a light sample in proportion to each emitter's `sampling_weight` (uniformly by
default). In a room lit by a key light, a lamp behind a shade, the sky through a window and a ceiling fixture,
most uniform picks go to lights that add little to the pixel, or are blocked: the noise of every matte surface
comes from those picks. Weighting by contribution changes which samples are drawn, not what they estimate
(Mitsuba divides by the probability it picked), so the expected image stays the same; a floor keeps every light
sampled, so a light the probe misses still converges.
"""

from __future__ import annotations

import numpy as np

from clearstereo.colour import LUMA

PROBE = (48, 27)  # pixel centres probed across the left view (a coarser 16x9 for the scalar variant)
LIGHT_SAMPLES = 3  # per axis: stratified points on each light (an area light or the sky is not a point)
FLOOR = 0.2  # share of light samples spread evenly over all lights, whatever the probe says


def weights_from(contribution: np.ndarray) -> np.ndarray:
    """Sampling weights (summing to 1) from each light's probed contribution, with the uniform floor."""
    n = len(contribution)
    total = float(contribution.sum())
    if n == 0 or not np.isfinite(total) or total <= 0:
        return np.full(n, 1.0 / max(n, 1))
    return (1.0 - FLOOR) * contribution / total + FLOOR / n


def contributions(mi, mscene, sensor) -> np.ndarray:
    """Per emitter: the summed luminance it casts on the first surfaces seen at a grid of pixels (irradiance
    from unblocked light samples on the side of the surface the camera sees, foreshortened by its normal), by
    Mitsuba's own emitter sampling. Glass and mirrors are scored as the surfaces they are, a rough guide."""
    import drjit as dr

    n = len(mscene.emitters())
    scalar = mi.variant().startswith("scalar")
    gx, gy = (16, 9) if scalar else PROBE
    k = 1 if scalar else LIGHT_SAMPLES
    x, y = np.meshgrid((np.arange(gx) + 0.5) / gx, (np.arange(gy) + 0.5) / gy)
    su, sv = np.meshgrid((np.arange(k) + 0.5) / k, (np.arange(k) + 0.5) / k)
    pix, emitter, sample = (a.ravel() for a in np.meshgrid(np.arange(gx * gy), np.arange(n), np.arange(k * k), indexing="ij"))
    px, py, lu, lv = x.ravel()[pix], y.ravel()[pix], su.ravel()[sample], sv.ravel()[sample]
    if scalar:  # one lane at a time (a first command without LLVM): the coarse grid only
        c = np.zeros(len(pix))
        emitters = mscene.emitters()
        for j in range(len(pix)):
            ray, _ = sensor.sample_ray(0.0, 0.0, mi.Point2f(px[j], py[j]), mi.Point2f(0.5, 0.5))
            si = mscene.ray_intersect(ray)
            if not si.is_valid():
                continue
            ds, w = emitters[emitter[j]].sample_direction(si, mi.Point2f(lu[j], lv[j]), True)
            cos = dr.dot(si.n, ds.d) * dr.sign(dr.dot(si.n, -ray.d))
            if ds.pdf > 0 and cos > 0 and not mscene.ray_test(si.spawn_ray_to(ds.p)):
                c[j] = cos * float(np.dot(LUMA, [w[0], w[1], w[2]]))
    else:
        ray, _ = sensor.sample_ray(0.0, 0.0, mi.Point2f(px, py), mi.Point2f(0.5, 0.5))
        si = mscene.ray_intersect(ray)
        ptr = dr.gather(mi.EmitterPtr, mscene.emitters_dr(), mi.UInt32(emitter))
        ds, w = ptr.sample_direction(si, mi.Point2f(lu, lv), si.is_valid())
        cos = dr.dot(si.n, ds.d) * dr.sign(dr.dot(si.n, -ray.d))  # lit from the side the camera sees
        lit = si.is_valid() & (ds.pdf > 0) & (cos > 0)
        lit &= ~mscene.ray_test(si.spawn_ray_to(ds.p), lit)
        value = cos * (LUMA[0] * w[0] + LUMA[1] * w[1] + LUMA[2] * w[2])
        c = np.array(dr.select(lit, value, 0.0), dtype=np.float64)
    return np.bincount(emitter, weights=np.nan_to_num(c), minlength=n)


def set_light_weights(mi, mscene, sensor) -> np.ndarray:
    """Set every emitter's sampling weight from the probe; returns the weights (in mscene.emitters() order)."""
    emitters = mscene.emitters()
    if len(emitters) < 2:
        return np.ones(len(emitters))
    weights = weights_from(contributions(mi, mscene, sensor))
    params = mi.traverse(mscene)
    keys = [k for k in params.keys() if k.endswith(".sampling_weight") and not k.endswith("silhouette_sampling_weight")]
    by_node = {id(params.properties[k][2]): k for k in keys}  # area emitters have no id of their own: by object
    for e, w in zip(emitters, weights):
        params[by_node[id(e)]] = float(w)
    params.update()
    return weights
