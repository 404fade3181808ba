"""The viewport's own render settings, stored on the scene as scene.tempera_viewport.

The final render's settings (scene.tempera) stay the final render's; the viewport takes its
seed, threads, bounces and pixel filter from them, and its own sample budget and algorithm
from here: path tracing by default, because it converges fastest at the low sample counts a
viewport shows, and its first pass at a divided resolution so that a change shows at once.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty

from .properties import ALGORITHMS, HALTS
from .settings import render_settings


class TemperaViewportSettings(bpy.types.PropertyGroup):
    algorithm: EnumProperty(
        name="Algorithm", items=ALGORITHMS, default='PT',
        description="How the viewport finds light paths. Path tracing shows a usable image "
                    "after the fewest samples; Metropolis spends its first seconds on the "
                    "bootstrap")
    halt: EnumProperty(
        name="Stop After", items=HALTS, default='SAMPLES',
        description="When the viewport stops refining the image")
    samples: IntProperty(
        name="Samples", default=1024, min=1, soft_max=16384,
        description="Samples per pixel the viewport accumulates before it stops")
    time_limit: FloatProperty(
        name="Time Limit", default=60.0, min=0.1, soft_max=3600.0, unit='TIME_ABSOLUTE',
        description="Seconds the viewport refines the image after a change")
    start_divider: IntProperty(
        name="Start Resolution Divider", default=8, min=1, max=64,
        description="After a change, the first pass renders one sample per pixel at this "
                    "fraction of the view's resolution, and the next ones at twice, four "
                    "times... the pixels along each side up to half of it (1: none), so that "
                    "edits show at once")
    preview_samples: IntProperty(
        name="Preview Samples", default=16, min=1, soft_max=1024,
        description="Samples per pixel of the material, light and world previews")


def viewport_settings(scene):
    """(RenderSettings, start divider) of the viewport of `scene`."""
    props = scene.tempera_viewport
    spp = props.samples if props.halt in {'SAMPLES', 'BOTH'} else None
    seconds = float(f"{props.time_limit:.7g}") if props.halt in {'TIME', 'BOTH'} else None
    settings = render_settings(scene.tempera, frame=scene.frame_current,
                               algorithm=props.algorithm.lower(), spp=spp, time=seconds)
    return settings, props.start_divider


def preview_settings(scene):
    """RenderSettings of a material/light/world preview: path tracing, a small budget.

    The preview scene is Blender's own, whose scene.tempera keeps its defaults; the sample
    count is the preview scene's preview_samples (16 unless a script sets it).
    """
    props = getattr(scene, "tempera_viewport", None)
    spp = props.preview_samples if props is not None else 16
    return render_settings(scene.tempera, algorithm="pt", spp=spp, time=None)


def register():
    bpy.utils.register_class(TemperaViewportSettings)
    bpy.types.Scene.tempera_viewport = PointerProperty(type=TemperaViewportSettings,
                                                       name="Tempera Viewport")


def unregister():
    del bpy.types.Scene.tempera_viewport
    bpy.utils.unregister_class(TemperaViewportSettings)
