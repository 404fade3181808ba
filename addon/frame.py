"""The flat float32 pixels a RenderResult takes, filled from the renderer's image.

RenderResult rows run bottom to top, the renderer's top to bottom: the renderer writes
straight into a row-flipped view of the buffer, so a full-frame fill makes no extra copy.
"""
import time

import numpy as np


class Frame:
    def __init__(self, width, height, region=None):
        self.shape = (height, width, 4)
        self.region = region  # None, or the (x0, y0, x1, y1) a border render keeps
        self.buffer = np.empty(self.shape, np.float32)

    def fill(self, renderer) -> np.ndarray:
        """The renderer's current image, as the flat array to hand Blender."""
        full = self.buffer
        renderer.image(out=full[::-1])
        if self.region is None:
            return full.reshape(-1)
        x0, y0, x1, y1 = self.region
        return np.ascontiguousarray(full[y0:y1, x0:x1]).reshape(-1)

    def fill_measured(self, renderer):
        """fill(), with the CPU and wall seconds it took on the calling thread."""
        cpu, wall = time.thread_time(), time.perf_counter()
        pixels = self.fill(renderer)
        return pixels, time.thread_time() - cpu, time.perf_counter() - wall


def border_region(render, width, height):
    """The pixels of a border render, as Blender computes them, bottom-up; None for none.

    Blender's RenderResult then covers only this region. Tempera renders the whole frame
    and keeps the region (the core has no region of interest yet).
    """
    if not render.use_border:
        return None
    f = np.float32  # Blender multiplies in float and truncates: do the same
    x0, x1 = int(f(render.border_min_x) * f(width)), int(f(render.border_max_x) * f(width))
    y0, y1 = int(f(render.border_min_y) * f(height)), int(f(render.border_max_y) * f(height))
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return x0, y0, x1, y1
