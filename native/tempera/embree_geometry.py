"""Gives an embreex scene its triangles through Embree's own C API, sharing our arrays.

embreex's TriangleMesh copies vertices and indices element by element through Python
indexing: 0.63 s of the 1.43 s from export to first image of a 1M-triangle scene (measured,
docs/BENCHMARKS.md). Embree itself can read the buffers in place
(rtcSetSharedGeometryBuffer), which takes milliseconds. embreex does not expose its scene
handle to Python, so it is read from the EmbreeScene object, at the place its declaration
(embreex/rtcore_scene.pxd: the RTCScene, `public int is_committed`, the EmbreeDevice) puts
it, and only after checks that cannot pass by accident: the device reference must sit where
the layout says, `is_committed` must follow writes to it, and Embree must report the
handle's device as the one the EmbreeDevice holds. Any failed check, or a library that
cannot be found, falls back to TriangleMesh (same BVH, same primitive ids, only slower).
"""
from __future__ import annotations

import ctypes
import os
import sys

import numpy as np

# Embree 4's rtcore_common.h / rtcore_buffer.h / rtcore_geometry.h.
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX, _BUFFER_TYPE_VERTEX = 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_WORD = ctypes.sizeof(ctypes.c_void_p)
# CPython's object header (reference count, type): where a cdef class's fields begin.
_HEAD = sys.getsizeof(object()) if not hasattr(sys, "gettotalrefcount") else None


def _loaded_embree() -> ctypes.CDLL | None:
    """The libembree4 this process already loaded for embreex, from embreex's own wheel
    (the same instance, so its handles are valid in it), or None."""
    import embreex

    # The wheel's bundled libraries sit beside the package (auditwheel's embreex.libs).
    bundled = os.path.realpath(os.path.join(os.path.dirname(embreex.__file__), os.pardir,
                                            "embreex.libs"))
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                path = line.split()[-1]
                if ("libembree4" in os.path.basename(path) and os.path.isfile(path)
                        and os.path.dirname(os.path.realpath(path)) == bundled):
                    return _declare(ctypes.CDLL(path))
    except OSError:
        return None
    return None


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    p, u, s = ctypes.c_void_p, ctypes.c_uint, ctypes.c_size_t
    lib.rtcGetSceneDevice.restype, lib.rtcGetSceneDevice.argtypes = p, [p]
    lib.rtcReleaseDevice.restype, lib.rtcReleaseDevice.argtypes = None, [p]
    lib.rtcNewGeometry.restype, lib.rtcNewGeometry.argtypes = p, [p, ctypes.c_int]
    lib.rtcSetSharedGeometryBuffer.restype = None
    lib.rtcSetSharedGeometryBuffer.argtypes = [p, ctypes.c_int, u, ctypes.c_int, p, s, s, s]
    lib.rtcCommitGeometry.restype, lib.rtcCommitGeometry.argtypes = None, [p]
    lib.rtcAttachGeometry.restype, lib.rtcAttachGeometry.argtypes = u, [p, p]
    lib.rtcReleaseGeometry.restype, lib.rtcReleaseGeometry.argtypes = None, [p]
    return lib


def _word(address: int) -> int:
    return ctypes.c_void_p.from_address(address).value or 0


def _handles(scene, device, lib) -> tuple[int, int] | None:
    """(RTCDevice, RTCScene) of an EmbreeScene built on `device`, or None if the object's
    layout is not the one declared."""
    if _HEAD is None:
        return None
    base = id(scene)
    device_field = base + _HEAD + 2 * _WORD   # after the RTCScene and the (padded) int
    if _word(device_field) != id(device):
        return None
    committed = ctypes.c_int.from_address(base + _HEAD + _WORD)
    original = scene.is_committed
    for probe in (original + 1, original):
        scene.is_committed = probe
        if committed.value != probe:
            scene.is_committed = original
            return None
    scene_handle, device_handle = _word(base + _HEAD), _word(id(device) + _HEAD)
    if not (scene_handle and device_handle):
        return None
    reported = lib.rtcGetSceneDevice(scene_handle)  # takes a reference: give it back
    if reported:
        lib.rtcReleaseDevice(reported)
    return (device_handle, scene_handle) if reported == device_handle else None


class SharedTriangles:
    """The triangle buffers Embree reads in place: keep this alive as long as the scene."""

    def __init__(self, positions: np.ndarray, triangles: np.ndarray):
        # Embree reads a float3 vertex with 16-byte loads, so the buffers end with padding.
        nv, nt = len(positions), len(triangles)
        self.vertices = np.zeros(3 * nv + 1, np.float32)
        self.vertices[:3 * nv] = np.asarray(positions, np.float32).reshape(-1)
        self.indices = np.zeros(3 * nt + 1, np.uint32)
        self.indices[:3 * nt] = np.asarray(triangles).reshape(-1)
        self.num_vertices, self.num_triangles = nv, nt


def attach_triangles(positions: np.ndarray, triangles: np.ndarray):
    """A new embreex EmbreeScene holding one triangle mesh (geometry id 0, primitive id =
    triangle index), and what must outlive it: the SharedTriangles, or the TriangleMesh of
    the fallback. `triangles` must index `positions` (the core has checked them)."""
    import embreex.mesh_construction as mesh_construction
    import embreex.rtcore as rtcore
    import embreex.rtcore_scene as rtcore_scene

    device = rtcore.EmbreeDevice()
    scene = rtcore_scene.EmbreeScene(device)
    lib = _loaded_embree()
    handles = _handles(scene, device, lib) if lib is not None else None
    if handles is None:
        return scene, mesh_construction.TriangleMesh(scene, positions, triangles)
    device_handle, scene_handle = handles
    shared = SharedTriangles(positions, triangles)
    geometry = lib.rtcNewGeometry(device_handle, _GEOMETRY_TYPE_TRIANGLE)
    if not geometry:
        return scene, mesh_construction.TriangleMesh(scene, positions, triangles)
    lib.rtcSetSharedGeometryBuffer(geometry, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3,
                                   shared.vertices.ctypes.data, 0, 12, shared.num_vertices)
    lib.rtcSetSharedGeometryBuffer(geometry, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3,
                                   shared.indices.ctypes.data, 0, 12, shared.num_triangles)
    lib.rtcCommitGeometry(geometry)
    geometry_id = lib.rtcAttachGeometry(scene_handle, geometry)
    lib.rtcReleaseGeometry(geometry)  # the scene holds it now
    if geometry_id != 0:
        raise RuntimeError(f"embree gave the mesh geometry id {geometry_id}, expected 0")
    return scene, shared
