"""Export with the depsgraph a real render evaluates, outside a RenderEngine.

bpy.context.evaluated_depsgraph_get() evaluates for the viewport: it keeps objects that are
disabled for rendering and uses viewport modifier settings. Headless callers (render.py,
tests) instead start a render with a tiny engine whose render() only exports, so they see
exactly what a Tempera render sees.
"""
import bpy

from tempera import SceneError

from . import export_scene


class _ExportOnlyEngine(bpy.types.RenderEngine):
    bl_idname = "TEMPERA_EXPORT_ONLY"
    bl_label = "Tempera (export only)"
    outcome = None
    kwargs = {}

    def render(self, depsgraph):
        # Blender only logs exceptions raised in render(): carry them out by hand.
        try:
            _ExportOnlyEngine.outcome = export_scene(depsgraph, frame_set=self.frame_set,
                                                     **_ExportOnlyEngine.kwargs)
        except Exception as error:  # noqa: BLE001
            _ExportOnlyEngine.outcome = error


def export_for_render(scene=None, **kwargs):
    """SceneData of `scene` (default: the context's) as a render would export it."""
    scene = scene or bpy.context.scene
    if scene.camera is None:  # Blender refuses to start the render without one
        raise SceneError("the scene has no active camera")
    if not _ExportOnlyEngine.is_registered:
        bpy.utils.register_class(_ExportOnlyEngine)
    previous = scene.render.engine
    _ExportOnlyEngine.outcome, _ExportOnlyEngine.kwargs = None, kwargs
    scene.render.engine = _ExportOnlyEngine.bl_idname
    try:
        bpy.ops.render.render(scene=scene.name)
    except RuntimeError as error:  # Blender's own refusal, e.g. a camera that is not one
        raise SceneError(str(error).strip().splitlines()[-1]) from None
    finally:
        scene.render.engine = previous
    outcome = _ExportOnlyEngine.outcome
    _ExportOnlyEngine.outcome = None
    if isinstance(outcome, BaseException):
        raise outcome
    if outcome is None:
        raise RuntimeError("the export-only render did not run")
    return outcome
