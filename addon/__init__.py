"""Tempera, the Blender extension: a physically based render engine.

Registration only: the settings (properties.py), the RenderEngine (engine.py) and the
panels (ui.py). The native core comes from the tempera-render wheel the extension ships.
"""
import bpy

from . import engine, properties, ui, viewport_properties


def register():
    properties.register()
    viewport_properties.register()
    bpy.utils.register_class(engine.TemperaRenderEngine)
    ui.register()


def unregister():
    ui.unregister()
    bpy.utils.unregister_class(engine.TemperaRenderEngine)
    viewport_properties.unregister()
    properties.unregister()
