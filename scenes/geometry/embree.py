"""First hits and occlusion on float32 triangles: Embree 4 through its C API, in the library the embreex
wheel ships (embreex stays the dependency that brings it).

Why not embreex's own classes: its mesh constructor reads the numpy array one element at a time through
Python (1-2 us a triangle, with the interpreter's lock held that the renderer's scene translation beside the
ground truth needs: 60-150 ms a room), and each of its scenes opens a device of its own. Here numpy fills
Embree's buffers and a compiled loop (numba) calls rtcIntersect1 / rtcOccluded1 once a ray without the lock.
The rays are set up as embreex sets them (tnear 0, tfar 1e37 unless given, every mask bit, no flags,
default query arguments) on a scene with its flag (robust) and its buffers (4 floats a vertex, 3 vertices a
triangle), so every answer is embreex's, ray for ray (tests/scenes/test_embree.py traces both).
"""

from __future__ import annotations

import ctypes
import os
from concurrent.futures import ThreadPoolExecutor
from functools import cache
from pathlib import Path

import numpy as np
from numba import njit, types

# rtcore_common.h / rtcore_buffer.h / rtcore_scene.h (Embree 4)
_GEOMETRY_TRIANGLE, _BUFFER_INDEX, _BUFFER_VERTEX = 0, 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_SCENE_FLAG_ROBUST = 1 << 2
_INVALID = 0xFFFFFFFF
_FAR = np.float32(1e37)  # embreex's tfar where none is given
PER_THREAD = 65536  # rays: a batch is split among threads only where each gets at least this many


def library_path() -> Path:
    """Where the embreex wheel keeps libembree4 (auditwheel: embreex.libs beside the package; delocate:
    embreex/.dylibs; Windows: a DLL in either)."""
    import embreex

    here = Path(embreex.__file__).parent
    found = sorted(
        p for pattern in ("embreex.libs/*embree4*", "embreex/.dylibs/*embree4*", "embreex/*embree4*.dll") for p in here.parent.glob(pattern)
    )
    if not found:
        raise RuntimeError(f"embreex is installed ({here}) but its Embree 4 library is not beside it; reinstall embreex")
    return found[0]


@cache
def _library() -> ctypes.CDLL:
    import llvmlite.binding

    path = str(library_path())
    llvmlite.binding.load_library_permanently(path)  # the compiled loops call it by symbol name
    lib = ctypes.CDLL(path)
    p, u, i, z = ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t
    for name, restype, argtypes in (
        ("rtcNewDevice", p, [ctypes.c_char_p]),
        ("rtcGetDeviceError", i, [p]),
        ("rtcNewScene", p, [p]),
        ("rtcSetSceneFlags", None, [p, i]),
        ("rtcCommitScene", None, [p]),
        ("rtcReleaseScene", None, [p]),
        ("rtcNewGeometry", p, [p, i]),
        ("rtcSetNewGeometryBuffer", p, [p, i, u, i, z, z]),
        ("rtcCommitGeometry", None, [p]),
        ("rtcAttachGeometry", u, [p, p]),
        ("rtcReleaseGeometry", None, [p]),
    ):
        getattr(lib, name).restype, getattr(lib, name).argtypes = restype, argtypes
    return lib


@cache
def _device() -> int:
    """One device a process (its threads build every scene's BVH)."""
    device = _library().rtcNewDevice(None)
    if not device:
        raise RuntimeError("Embree could not create a device (rtcNewDevice returned NULL)")
    return device


def _mapped(address: int, dtype, shape) -> np.ndarray:
    return np.ctypeslib.as_array(ctypes.cast(address, ctypes.POINTER(np.ctypeslib.as_ctypes_type(dtype))), shape)


class Triangles:
    """An Embree scene of triangles (N, 3, 3), rounded to float32, its BVH built at once."""

    def __init__(self, tri: np.ndarray):
        lib, device = _library(), _device()
        self._lib = lib
        self.handle = lib.rtcNewScene(device)
        lib.rtcSetSceneFlags(self.handle, _SCENE_FLAG_ROBUST)
        n = len(tri)
        if n:
            geom = lib.rtcNewGeometry(device, _GEOMETRY_TRIANGLE)
            vertex = lib.rtcSetNewGeometryBuffer(geom, _BUFFER_VERTEX, 0, _FORMAT_FLOAT3, 16, 3 * n)
            index = lib.rtcSetNewGeometryBuffer(geom, _BUFFER_INDEX, 0, _FORMAT_UINT3, 12, n)
            if vertex and index:
                _mapped(vertex, np.float32, (3 * n, 4))[:, :3] = np.asarray(tri).reshape(-1, 3)
                _mapped(index, np.uint32, (3 * n,))[:] = np.arange(3 * n, dtype=np.uint32)
                lib.rtcCommitGeometry(geom)
                lib.rtcAttachGeometry(self.handle, geom)
            lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(self.handle)
        error = lib.rtcGetDeviceError(device)
        if error:
            raise RuntimeError(f"Embree failed to build a scene of {n} triangles (RTCError {error})")

    def __del__(self):
        if getattr(self, "handle", None):
            self._lib.rtcReleaseScene(self.handle)

    def first_hits(self, origins: np.ndarray, dirs: np.ndarray, tfar: float = _FAR) -> tuple[np.ndarray, np.ndarray]:
        """The triangle each ray (origins: one per ray, or one for all) hits first before `tfar` and its
        float32 distance: (int64, -1 where none; float32, tfar where none)."""
        return self._run(origins, dirs, tfar, occlusion=False)

    def occluded(self, origins: np.ndarray, dirs: np.ndarray, tfar: float) -> np.ndarray:
        """True where something is hit before tfar."""
        return self._run(origins, dirs, tfar, occlusion=True)[0] == 0

    def _run(self, origins, dirs, tfar, occlusion: bool):
        """Large batches in threads: each ray's answer is its own, so the split changes no result."""
        o, d = np.ascontiguousarray(origins, np.float64).reshape(-1, 3), np.ascontiguousarray(dirs, np.float64)
        n = len(d)
        prim, t = np.empty(n, np.int64), np.empty(n, np.float32)
        shared = len(o) == 1

        def part(c: slice) -> None:
            _trace(self.handle, o if shared else o[c], d[c], np.float32(tfar), occlusion, prim[c], t[c])

        parts = min(os.cpu_count() or 1, n // PER_THREAD)
        if parts < 2:
            part(slice(0, n))
        else:
            bounds = np.linspace(0, n, parts + 1).astype(int)
            with ThreadPoolExecutor(parts, thread_name_prefix="embree") as pool:
                list(pool.map(part, [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:])]))
        return prim, t


_library()  # the symbols must be known before the loops below are compiled or loaded from the cache
# Pointers passed as integers: the same register either way on the 64-bit ABIs Embree supports.
_intersect1 = types.ExternalFunction("rtcIntersect1", types.void(types.intp, types.intp, types.intp))
_occluded1 = types.ExternalFunction("rtcOccluded1", types.void(types.intp, types.intp, types.intp))


@njit(cache=True, nogil=True)
def _trace(scene, origins, dirs, tfar, occlusion, prim, t):
    """One RTCRayHit (struct RTCRay: org, tnear, dir, time, tfar, mask, id, flags; then struct RTCHit, its
    primID at word 17 and geomID at 18), 16-byte aligned, filled and traced ray by ray."""
    buf = np.zeros(40, np.float32)
    bits = buf.view(np.uint32)
    base = buf.ctypes.data
    k = (((base + 15) & ~15) - base) // 4
    ray = base + 4 * k
    for i in range(len(dirs)):
        j = 0 if len(origins) == 1 else i
        buf[k], buf[k + 1], buf[k + 2], buf[k + 3] = origins[j, 0], origins[j, 1], origins[j, 2], 0.0
        buf[k + 4], buf[k + 5], buf[k + 6], buf[k + 7] = dirs[i, 0], dirs[i, 1], dirs[i, 2], 0.0
        buf[k + 8] = tfar
        bits[k + 9], bits[k + 10], bits[k + 11] = _INVALID, 0, 0
        if occlusion:
            _occluded1(scene, ray, 0)
            prim[i] = 0 if buf[k + 8] < 0 else -1  # Embree sets tfar to -inf where the ray is blocked
        else:
            bits[k + 17], bits[k + 18], bits[k + 19] = _INVALID, _INVALID, _INVALID
            _intersect1(scene, ray, 0)
            prim[i] = -1 if bits[k + 17] == _INVALID else np.int64(bits[k + 17])
        t[i] = buf[k + 8]
