"""The scene's colour management settings → tempera.color_management.DisplayView, so that
headless output (render.py's PNGs) equals what Blender itself saves."""
import os

import bpy

from tempera.color_management import DisplayView, ViewSettings


def ocio_config_path() -> str:
    """The config Blender uses: $OCIO if set (and a file), else the one it ships."""
    env = os.environ.get("OCIO")
    return env if env and os.path.isfile(env) else os.path.join(
        bpy.utils.resource_path('LOCAL'), "datafiles", "colormanagement", "config.ocio")


def display_view(scene, warn) -> DisplayView:
    """The display transform of `scene`; warn(message) for settings it cannot follow."""
    view = scene.view_settings
    if view.use_curve_mapping:
        warn("Color Management > Use Curves is not supported in saved PNGs; the curve is ignored")
    if getattr(view, "use_white_balance", False):
        warn("Color Management > White Balance is not supported in saved PNGs; it is ignored")
    settings = ViewSettings(display_device=scene.display_settings.display_device,
                            view_transform=view.view_transform, look=view.look,
                            exposure=view.exposure, gamma=view.gamma,
                            dither=scene.render.dither_intensity)
    return DisplayView(ocio_config_path(), settings)
