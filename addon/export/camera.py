"""The scene camera → tempera.Camera (perspective only).

The image plane follows Blender's own view-plane computation (BKE_camera_params_compute_viewplane):
the sensor's fitted dimension spans sensor/lens at distance 1, the other dimension follows
from the resolution and pixel aspect, and the shift is a fraction of the fitted dimension.
"""
import numpy as np

from tempera import Camera, SceneError


def render_resolution(render):
    """Pixels after the percentage scale, rounded down as Blender does."""
    scale = render.resolution_percentage
    return render.resolution_x * scale // 100, render.resolution_y * scale // 100


def image_plane(cam, width, height, aspect_x, aspect_y):
    """(half_width, half_height, shift_x, shift_y) of the image plane at distance 1."""
    if width <= 0 or height <= 0:
        return 0.0, 0.0, 0.0, 0.0      # an empty image; SceneData.validate reports it
    ycor = aspect_y / aspect_x          # height of a pixel relative to its width
    # AUTO fits sensor_width to the larger image dimension; VERTICAL fits sensor_height.
    sensor = cam.sensor_height if cam.sensor_fit == 'VERTICAL' else cam.sensor_width
    fit = cam.sensor_fit
    if fit == 'AUTO':
        fit = 'HORIZONTAL' if aspect_x * width >= aspect_y * height else 'VERTICAL'
    fitted = sensor / cam.lens          # extent of the fitted dimension at distance 1
    if fit == 'HORIZONTAL':
        half_width = 0.5 * fitted
        half_height = half_width * ycor * height / width
    else:
        half_height = 0.5 * fitted
        half_width = half_height * width / (ycor * height)
    return half_width, half_height, cam.shift_x * fitted, cam.shift_y * fitted


def without_scale(matrix: np.ndarray) -> np.ndarray:
    """A rigid transform with the same position, view axis (-Z) and up direction."""
    m = np.array(matrix, dtype=np.float64)
    z = m[:3, 2] / np.linalg.norm(m[:3, 2])
    y = m[:3, 1] - np.dot(m[:3, 1], z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    if np.dot(x, m[:3, 0]) < 0:
        x = -x      # keep a mirrored camera mirrored
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y, z
    return m


def export_camera(scene, depsgraph, log):
    ob = scene.camera
    if ob is None:
        return None     # SceneData.validate reports it
    if ob.type != 'CAMERA':
        raise SceneError(f"the scene camera '{ob.name}' is a {ob.type.lower()} object, not a camera")
    ob = ob.evaluated_get(depsgraph)
    cam = ob.data
    if cam.type != 'PERSP':
        # A perspective fallback would render a different picture: better to stop and say so.
        raise SceneError(f"camera '{ob.name}': {cam.type.lower()} cameras are not supported; "
                         f"use a perspective camera")
    if cam.dof.use_dof:
        log.add(f"camera '{ob.name}': depth of field is not supported; rendered in focus")
    render = scene.render
    width, height = render_resolution(render)
    half_width, half_height, shift_x, shift_y = image_plane(
        cam, width, height, render.pixel_aspect_x, render.pixel_aspect_y)
    return Camera(
        to_world=without_scale(ob.matrix_world),
        width=width, height=height,
        half_width=half_width, half_height=half_height,
        shift_x=shift_x, shift_y=shift_y,
        clip_start=cam.clip_start, clip_end=cam.clip_end,
        name=ob.name,
    )
