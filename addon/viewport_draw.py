"""Drawing the viewport's image with Blender's gpu module: the one part that needs a window.

It is kept to uploading the finished display-referred pixels (viewport_image.py) as a
texture when a new image arrives, and drawing that texture over its placement in the region
on every redraw. A timer on Blender's thread asks the 3D views to redraw when the session
has a new image, so that nothing redraws while the image stands still.
"""
import weakref

import bpy

TICK = 0.03     # seconds between the timer's looks at the session (a flag read)


class ViewportTexture:
    def __init__(self):
        self.texture = None
        self.placement = None

    def update(self, image) -> None:
        """A ViewportImage → the texture (the only copy Blender's thread makes)."""
        import gpu

        buffer = gpu.types.Buffer('FLOAT', image.width * image.height * 4, image.pixels)
        self.texture = gpu.types.GPUTexture((image.width, image.height), format='RGBA16F',
                                            data=buffer)
        self.placement = image.placement

    def draw(self) -> None:
        if self.texture is None:
            return
        import gpu
        from gpu_extras.presets import draw_texture_2d

        p = self.placement
        gpu.state.blend_set('ALPHA_PREMULT')
        draw_texture_2d(self.texture, (p.x, p.y), p.width, p.height)
        gpu.state.blend_set('NONE')


def watch(session) -> None:
    """Redraw the 3D views whenever `session` has a new image, until it closes."""
    ref = weakref.ref(session)

    def tick():
        s = ref()
        if s is None or s.closed:
            return None
        if s.has_new_image:
            for window in bpy.context.window_manager.windows:
                for area in window.screen.areas:
                    if area.type == 'VIEW_3D':
                        area.tag_redraw()
        return TICK

    bpy.app.timers.register(tick, first_interval=TICK)
