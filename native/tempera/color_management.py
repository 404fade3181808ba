"""Display-referred images as Blender saves them: the scene-linear render through Blender's
OpenColorIO config with the scene's display device, view transform, look, exposure and
gamma, in the order Blender's own display processor applies them (intern/opencolorio:
exposure as a scale in scene linear, then the look into its process space, then the
display/view transform with looks bypassed, then gamma as an exponent 1 / gamma).

Measured against bpy 5.0.1's `Image.save_render` of the same float pixels: identical bytes
under Standard, AgX and Filmic, with and without looks, exposure and gamma, when dithering
is off (blender_tests/test_color_management.py). Dithering adds noise of Blender's
amplitude, not Blender's noise pattern.

No bpy here: addon/view_settings.py reads the scene's settings into a ViewSettings.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .image_io import opencolorio

# Blender's dither noise amplitude per unit of Render > Output > Dither (imbuf).
DITHER_SCALE = 0.0033


@dataclass
class ViewSettings:
    display_device: str = "sRGB"
    view_transform: str = "Standard"
    look: str = "None"
    exposure: float = 0.0       # stops
    gamma: float = 1.0
    dither: float = 0.0         # Blender's dither_intensity


class DisplayView:
    """The display transform of one config and one set of view settings."""

    def __init__(self, config_path: str, settings: ViewSettings):
        ocio = opencolorio()
        self.settings = settings
        try:
            config = ocio.Config.CreateFromFile(config_path)
        except Exception as error:  # noqa: BLE001 - OCIO raises its own exception type
            raise ValueError(f"cannot read the OpenColorIO config '{config_path}': {error}") from None
        if settings.display_device not in config.getDisplays():
            raise ValueError(f"display device '{settings.display_device}' is not in the "
                             f"OpenColorIO config")
        if settings.view_transform not in config.getViews(settings.display_device):
            raise ValueError(f"view transform '{settings.view_transform}' is not a view of "
                             f"display '{settings.display_device}'")
        group = ocio.GroupTransform()
        source = "scene_linear"
        if settings.exposure != 0.0:
            s = 2.0 ** settings.exposure
            scale = ocio.MatrixTransform()
            scale.setMatrix([s, 0, 0, 0, 0, s, 0, 0, 0, 0, s, 0, 0, 0, 0, 1])
            group.appendTransform(scale)
        use_look = settings.look not in ("", "None")
        if use_look:
            look = config.getLook(settings.look)
            if look is None:
                raise ValueError(f"look '{settings.look}' is not in the OpenColorIO config")
            transform = ocio.LookTransform()
            transform.setSrc(source)
            transform.setDst(look.getProcessSpace())
            transform.setLooks(settings.look)
            group.appendTransform(transform)
            source = look.getProcessSpace()
        view = ocio.DisplayViewTransform()
        view.setSrc(source)
        view.setLooksBypass(use_look)
        view.setDisplay(settings.display_device)
        view.setView(settings.view_transform)
        group.appendTransform(view)
        if settings.gamma != 1.0:
            exponent = ocio.ExponentTransform()
            g = 1.0 / max(settings.gamma, 1e-5)
            exponent.setValue([g, g, g, 1.0])
            group.appendTransform(exponent)
        self._processor = config.getProcessor(group).getDefaultCPUProcessor()

    def apply(self, rgba: np.ndarray) -> np.ndarray:
        """Display-referred float32 RGBA (alpha unchanged). Colour is un-premultiplied
        first where alpha is below 1, as Blender does for straight-alpha files."""
        rgba = np.array(rgba, np.float32, copy=True, order="C")
        rgba[..., :3] = np.nan_to_num(rgba[..., :3], nan=0.0, posinf=0.0, neginf=0.0)
        alpha = rgba[..., 3:4]
        partial = (alpha > 0) & (alpha < 1)
        rgba[..., :3] = np.where(partial, rgba[..., :3] / np.where(partial, alpha, 1), rgba[..., :3])
        self._processor.applyRGBA(rgba)
        return rgba

    def to_bytes(self, rgba: np.ndarray, seed: int = 0) -> np.ndarray:
        """8-bit display-referred RGBA, rounded (and dithered as Blender's setting asks)."""
        display = self.apply(rgba)
        if self.settings.dither > 0:
            noise = np.random.default_rng(seed).uniform(-1.0, 1.0, display.shape[:2] + (3,))
            display[..., :3] += (DITHER_SCALE * self.settings.dither * noise).astype(np.float32)
        return (np.clip(display, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def write_display_png(path: str, rgba: np.ndarray, view: DisplayView) -> None:
    """An 8-bit RGBA PNG of a scene-linear image (row 0 at the top) through `view`."""
    from .image_io import _write, openimageio

    _write(path, np.ascontiguousarray(view.to_bytes(rgba)), openimageio().UINT8)
