"""RenderEngine.view_update and view_draw: the glue between Blender's viewport calls and
the GPU-free session (viewport_session.py). One session per engine: Blender makes an engine
for each 3D view in Rendered mode and frees it when the view leaves that mode or closes,
which closes the session (its workers stop at once)."""
from tempera import SceneError
from tempera.color_management import ViewSettings

from .export.warning_log import WarningLog
from .view_settings import ocio_config_path
from .viewport_properties import viewport_settings
from .viewport_session import ViewportSession
from .viewport_view import view_camera


def display_of(scene):
    """(OCIO config, ViewSettings) of the scene's view transform, for viewport_image."""
    view = scene.view_settings
    return ocio_config_path(), ViewSettings(
        display_device=scene.display_settings.display_device,
        view_transform=view.view_transform, look=view.look, exposure=view.exposure,
        gamma=view.gamma, dither=0.0)


def view_update(engine, context, depsgraph):
    scene = depsgraph.scene
    settings, divider = viewport_settings(scene)
    session = getattr(engine, "_viewport", None)
    if session is None:
        from .viewport_draw import ViewportTexture, watch
        session = engine._viewport = ViewportSession(settings, divider, display_of(scene))
        engine._viewport_texture = ViewportTexture()
        watch(session)
    else:
        session.set_settings(settings, divider, display_of(scene))
    session.sync(depsgraph)


def view_draw(engine, context, depsgraph):
    session = getattr(engine, "_viewport", None)
    if session is None:
        return
    scene = depsgraph.scene
    try:
        camera, placement = view_camera(scene, depsgraph, context.region, context.region_data,
                                        context.space_data, WarningLog())
    except SceneError as error:
        engine.update_stats("", f"Tempera: {error}")
        return
    session.set_view(camera, placement)
    texture = engine._viewport_texture
    image = session.take_image()
    if image is not None:
        texture.update(image)
    texture.draw()
    engine.update_stats("", status_text(session))


def status_text(session) -> str:
    """The view's status: the error, or the progress and the first export warning."""
    if session.error:
        return f"Tempera: {session.error}"
    if not session.warnings:
        return session.status
    more = len(session.warnings) - 1
    return (f"{session.status} | {session.warnings[0]}"
            + (f" (+{more} more in the console)" if more else ""))


def free(engine):
    session = getattr(engine, "_viewport", None)
    if session is not None:
        session.close()
