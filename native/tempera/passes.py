"""Data passes and the film's alpha from camera rays of their own (native/src/passes.h):
Alpha, Depth, Normal, Position, UV, Object and Material Index, the denoiser's Albedo and
Normal guides, and the passes a camera ray's first surface decides: Emission, Environment
and the Diffuse, Glossy and Transmission Color. Cheap beside the render (primary rays only, a few per pixel), the same
for every integrator, and noise-free in the lighting.

The names are Blender's render pass names (RenderEngine.add_pass / the compositor's).
"""
from __future__ import annotations

import numpy as np

from . import _core

# Blender's pass name -> channels, channel ids; the passes this module makes.
DATA_PASSES = {
    "Depth": (1, "Z"),
    "Normal": (3, "XYZ"),
    "Position": (3, "XYZ"),
    "UV": (3, "UVA"),
    "IndexOB": (1, "X"),
    "IndexMA": (1, "X"),
    "Denoising Albedo": (3, "RGB"),
    "Denoising Normal": (3, "XYZ"),
    "Emit": (3, "RGB"),
    "Env": (3, "RGB"),
    "DiffCol": (3, "RGB"),
    "GlossCol": (3, "RGB"),
    "TransCol": (3, "RGB"),
}
# Sums over every sample (the others average over the samples that saw a surface).
PER_SAMPLE = {"Emit": "emission", "Env": "environment", "DiffCol": "diffuse_color",
              "GlossCol": "glossy_color", "TransCol": "transmission_color"}
# Cycles' Depth where a pixel sees no surface.
BACKGROUND_DEPTH = 1e10
DEFAULT_SAMPLES = 16  # rays per pixel: alpha's standard error at an edge is below 1/8


def trace_passes(scene, samples: int = DEFAULT_SAMPLES, seed: int = 0) -> dict:
    """Every data pass and 'Alpha' for a tempera.NativeScene, as float32 (H, W, C) arrays
    (row 0 at the top), from `samples` camera rays per pixel."""
    data = scene.data
    holdout = [float(getattr(m, "holdout", 0.0)) for m in data.materials]
    tracer = _core.PassTracer(scene.core, seed=seed, holdout=holdout)
    embree = scene.still_tracer()   # with motion blur, the slice at mid-shutter
    o, d = tracer.ray_origins, tracer.ray_directions
    for _ in range(max(int(samples), 1)):
        n = tracer.start_round()
        while n:
            prim = embree.run(o[:n], d[:n]).astype(np.int32, copy=False)
            n = tracer.intersect_done(prim)
    return _finish(tracer.sums(), tracer.rounds, data)


def _finish(sums: dict, rounds: int, data) -> dict:
    hits = np.asarray(sums["hits"], np.float64)
    seen = hits > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(seen, 1.0 / hits, 0.0)
    out = {"Alpha": np.clip(1.0 - np.asarray(sums["held"]) / rounds, 0.0, 1.0)[..., None]}
    depth = np.where(seen, np.asarray(sums["depth"]) * inv, BACKGROUND_DEPTH)
    out["Depth"] = depth[..., None]
    normal = np.asarray(sums["normal"]) * inv[..., None]
    length = np.linalg.norm(normal, axis=-1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    out["Normal"] = normal
    out["Denoising Normal"] = normal
    out["Position"] = np.asarray(sums["position"]) * inv[..., None]
    uv = np.zeros(hits.shape + (3,))
    uv[..., :2] = np.asarray(sums["uv"]) * inv[..., None]
    uv[..., 2] = seen
    out["UV"] = uv
    out["Denoising Albedo"] = np.asarray(sums["albedo"]) * inv[..., None]
    for name, key in PER_SAMPLE.items():
        out[name] = np.asarray(sums[key]) / rounds
    ob_index, ma_index = _index_tables(data)
    first = np.asarray(sums["first_triangle"])
    hit = first >= 0
    out["IndexOB"] = np.where(hit, ob_index[np.maximum(first, 0)], 0.0)[..., None]
    out["IndexMA"] = np.where(hit, ma_index[np.maximum(first, 0)], 0.0)[..., None]
    return {k: np.ascontiguousarray(v, np.float32) for k, v in out.items()}


def _index_tables(data):
    """Per triangle its object's and its material's Pass Index (0 where not exported)."""
    T = data.num_triangles
    ob_index = np.zeros(max(T, 1), np.float32)
    indices = getattr(data, "object_pass_index", None) or {}
    for name, first, count in data.objects:
        ob_index[first:first + count] = indices.get(name, 0)
    ma = np.array([float(getattr(m, "pass_index", 0)) for m in data.materials] or [0.0], np.float32)
    ma_index = ma[data.material_ids] if T else np.zeros(1, np.float32)
    return ob_index, ma_index
