"""The renderer's image → the pixels the viewport's texture takes.

The display transform (the scene's view transform, look, exposure and gamma, through
Blender's own OCIO config) is applied here, on the render thread, with the same processor
that makes render.py's PNGs equal Blender's: the viewport then draws plain display-referred
pixels, and Blender's thread spends nothing on colour. gpu textures, like RenderResults,
start with the bottom row, the renderer's image with the top one. Alpha is 1 (the world
shows behind the scene, as in the final render), and nothing that is not finite survives.
"""
import numpy as np


def display_pixels(image: np.ndarray, view=None) -> np.ndarray:
    """An (H, W, 4) float32 scene-linear image, row 0 at the top → flat float32 RGBA,
    bottom row first, display-referred through `view` (a tempera DisplayView) if given."""
    if image.ndim != 3 or image.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {image.shape}")
    pixels = np.ascontiguousarray(image[::-1], np.float32)
    pixels[..., 3] = 1.0
    if not np.isfinite(pixels).all():
        np.nan_to_num(pixels, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
    if view is not None:
        pixels = view.apply(pixels)
    return pixels.reshape(-1)
