"""Tempera, the Blender extension. Registration comes with the RenderEngine; for now it is empty."""


def register():
    pass


def unregister():
    pass
