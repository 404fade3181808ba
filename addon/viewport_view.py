"""The 3D view's camera → tempera.Camera, and where its image goes in the region.

A free view follows Blender's own viewport projection (BKE_camera_params_from_view3d): the
view matrix, the view's lens on a 36 mm sensor fitted to the region's larger side, at the
viewport's initial zoom of 2 (so 50 mm shows about 72 degrees across); an orthographic view
spans dist * 36 / lens. Looking through the scene camera, the camera's frame sits where
Blender draws it inside the region (zoom and pan of the camera view), and Tempera renders
the whole region with that camera's projection extended beyond the frame, as Cycles does.

A render border (the view's own, or the scene's inside the camera view) crops the image
plane, so only the border's pixels are rendered; a resolution divider renders the same plane
with fewer pixels for the first pass.
"""
from dataclasses import dataclass, replace

import numpy as np

from tempera import Camera

from .export.camera import export_camera, without_scale

VIEWPORT_SENSOR = 36.0   # mm: Blender's DEFAULT_SENSOR_WIDTH
VIEWPORT_ZOOM = 2.0      # CAMERA_PARAM_ZOOM_INIT_PERSP


@dataclass(frozen=True)
class Placement:
    """The pixels of the region that the rendered image covers, bottom-up like Blender's."""
    x: int
    y: int
    width: int
    height: int


def view_camera(scene, depsgraph, region, rv3d, space, log):
    """(Camera at the region's size or its border's, Placement) of the 3D view."""
    width, height = region.width, region.height
    if rv3d.view_perspective == 'CAMERA' and scene.camera is not None:
        camera = through_camera(scene, depsgraph, region, rv3d, log)
        border = scene.render.border_min_x, scene.render.border_min_y, \
            scene.render.border_max_x, scene.render.border_max_y
        border = camera_border(region, rv3d, scene, border) if scene.render.use_border else None
    else:
        camera = free_view(rv3d, space, width, height)
        border = ((space.render_border_min_x, space.render_border_min_y,
                   space.render_border_max_x, space.render_border_max_y)
                  if space.use_render_border else None)
        if border is not None:
            border = tuple(int(round(v * s)) for v, s in
                           zip(border, (width, height, width, height)))
    if border is None or camera.projection not in ('PERSPECTIVE', 'ORTHOGRAPHIC'):
        return camera, Placement(0, 0, width, height)
    return crop(camera, *border)


def free_view(rv3d, space, width, height) -> Camera:
    to_world = without_scale(np.array(rv3d.view_matrix.inverted(), np.float64))
    lens = max(space.lens, 1e-3)
    if rv3d.is_perspective:
        fitted = VIEWPORT_SENSOR * VIEWPORT_ZOOM / lens   # the larger side at distance 1
        projection, clip_start, clip_end = 'PERSPECTIVE', space.clip_start, space.clip_end
    else:
        fitted = rv3d.view_distance * VIEWPORT_SENSOR * VIEWPORT_ZOOM / lens
        projection = 'ORTHOGRAPHIC'
        # Blender's orthographic view sees clip_end/2 either side of the view point: move
        # the rays' origin back by that much so that nothing in front of the plane is cut.
        back = 0.5 * space.clip_end
        to_world[:3, 3] += to_world[:3, 2] * back
        clip_start, clip_end = 0.0, space.clip_end
    half_width, half_height = half_extents(fitted, width, height)
    return Camera(to_world=to_world, width=width, height=height, half_width=half_width,
                  half_height=half_height, clip_start=clip_start, clip_end=clip_end,
                  name="Viewport", projection=projection)


def half_extents(fitted, width, height):
    if width >= height:
        return 0.5 * fitted, 0.5 * fitted * height / max(width, 1)
    return 0.5 * fitted * width / max(height, 1), 0.5 * fitted


def through_camera(scene, depsgraph, region, rv3d, log) -> Camera:
    """The scene camera, rendered over the whole region with its frame where Blender draws it."""
    camera = export_camera(scene, depsgraph, log)
    frame = camera_frame(region, rv3d, scene)
    if camera.projection not in ('PERSPECTIVE', 'ORTHOGRAPHIC') or frame is None:
        # Panoramas: the frame stretched over the region (their mapping is not linear).
        return replace(camera, width=region.width, height=region.height)
    return extend_to_region(camera, frame, region.width, region.height)


def extend_to_region(camera: Camera, frame, width, height) -> Camera:
    """camera's image plane, spanning `frame` (x0, y0, x1, y1 region pixels, bottom-up),
    extended to a width x height region."""
    x0, y0, x1, y1 = frame
    per_x = 2.0 * camera.half_width / max(x1 - x0, 1e-6)     # plane units per pixel
    per_y = 2.0 * camera.half_height / max(y1 - y0, 1e-6)
    return replace(camera, width=width, height=height,
                   half_width=0.5 * width * per_x, half_height=0.5 * height * per_y,
                   shift_x=camera.shift_x + (0.5 * width - 0.5 * (x0 + x1)) * per_x,
                   shift_y=camera.shift_y + (0.5 * height - 0.5 * (y0 + y1)) * per_y)


def camera_frame(region, rv3d, scene):
    """The scene camera's frame in region pixels (x0, y0, x1, y1), as the view draws it."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    ob = scene.camera
    corners = [ob.matrix_world @ c for c in ob.data.view_frame(scene=scene)]
    points = [location_3d_to_region_2d(region, rv3d, c) for c in corners]
    if any(p is None for p in points):
        return None
    xs, ys = [p.x for p in points], [p.y for p in points]
    return min(xs), min(ys), max(xs), max(ys)


def camera_border(region, rv3d, scene, border):
    """The scene's render border (fractions of the camera frame) in region pixels."""
    frame = camera_frame(region, rv3d, scene)
    if frame is None:
        return None
    x0, y0, x1, y1 = frame
    bx0, by0, bx1, by1 = border
    box = (x0 + bx0 * (x1 - x0), y0 + by0 * (y1 - y0), x0 + bx1 * (x1 - x0), y0 + by1 * (y1 - y0))
    box = [int(round(v)) for v in box]
    return (max(box[0], 0), max(box[1], 0), min(box[2], region.width), min(box[3], region.height))


def crop(camera: Camera, x0, y0, x1, y1):
    """(the camera rendering only pixels [x0, x1) x [y0, y1) of its image (bottom-up),
    their Placement). An empty border keeps one pixel, so the view never divides by zero."""
    x1, y1 = max(x1, x0 + 1), max(y1, y0 + 1)
    w, h = camera.width, camera.height
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    cropped = replace(camera, width=x1 - x0, height=y1 - y0,
                      half_width=camera.half_width * (x1 - x0) / w,
                      half_height=camera.half_height * (y1 - y0) / h,
                      shift_x=camera.shift_x + camera.half_width * (2.0 * cx / w - 1.0),
                      shift_y=camera.shift_y + camera.half_height * (2.0 * cy / h - 1.0))
    return cropped, Placement(x0, y0, x1 - x0, y1 - y0)


def divided(camera: Camera, divider: int) -> Camera:
    """The same image plane with about 1/divider of the pixels along each side."""
    if divider <= 1:
        return camera
    return replace(camera, width=max(1, camera.width // divider),
                   height=max(1, camera.height // divider))


def camera_key(camera):
    """What makes two cameras render different pixels, comparable with ==."""
    if camera is None:
        return None
    fields = vars(camera).copy()
    fields["to_world"] = np.asarray(camera.to_world, np.float64).tobytes()
    return tuple(sorted(fields.items()))
