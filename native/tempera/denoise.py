"""Denoising: Intel Open Image Denoise (pip `pyoidn`) on the finished image, guided by the
Denoising Albedo and Normal passes (tempera.passes), which come from camera rays of their
own and are noise-free in the lighting (hence clean_aux).

OIDN is trained on path-traced noise, which is independent from pixel to pixel. A
Metropolis image's noise is correlated: a chain leaves a run of splats along its path, so
its error comes in blotches several pixels wide that look like signal to the network and
survive denoising (docs/ALGORITHM.md, "Denoising a Metropolis image", has the measurement).
"""
from __future__ import annotations

import numpy as np


class DenoiserMissing(RuntimeError):
    pass


def available() -> bool:
    try:
        import pyoidn  # noqa: F401
    except ImportError:
        return False
    return True


def denoise(rgb: np.ndarray, albedo: np.ndarray | None = None,
            normal: np.ndarray | None = None) -> np.ndarray:
    """The denoised (H, W, 3) float32 image of a linear HDR `rgb`, with optional guides."""
    try:
        import pyoidn
    except ImportError:
        raise DenoiserMissing("denoising needs Intel Open Image Denoise: pip install pyoidn") from None
    color = np.ascontiguousarray(np.clip(np.nan_to_num(rgb[..., :3]), 0.0, None), np.float32)
    guides = {}
    if albedo is not None:
        guides["albedo"] = np.ascontiguousarray(np.clip(albedo[..., :3], 0.0, 1.0), np.float32)
        if normal is not None:  # OIDN takes a normal only with an albedo
            guides["normal"] = np.ascontiguousarray(np.clip(normal[..., :3], -1.0, 1.0), np.float32)
    out = pyoidn.denoise(color, hdr=True, clean_aux=bool(guides), **guides)
    return np.nan_to_num(np.asarray(out, np.float32), nan=0.0, posinf=0.0, neginf=0.0)
