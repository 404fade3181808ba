"""The scene camera → tempera.Camera: perspective, orthographic and panoramic, with depth of field.

The image plane follows Blender's own view-plane computation (BKE_camera_params_compute_viewplane):
the sensor's fitted dimension spans sensor/lens at distance 1 (ortho_scale in scene units for an
orthographic camera), the other dimension follows from the resolution and pixel aspect, and the
shift is a fraction of the fitted dimension. Depth of field, panoramic projections and clipping
follow Cycles' Blender sync (intern/cycles/blender/camera.cpp) and kernel (kernel/camera/).
"""
import numpy as np

from tempera import Camera, SceneError


def render_resolution(render):
    """Pixels after the percentage scale, rounded down as Blender does."""
    scale = render.resolution_percentage
    return render.resolution_x * scale // 100, render.resolution_y * scale // 100


def fitted_horizontally(cam, width, height, aspect_x, aspect_y):
    """Whether the sensor spans the image's width (else its height), as Blender fits it."""
    if cam.sensor_fit == 'AUTO':
        return aspect_x * width >= aspect_y * height
    return cam.sensor_fit == 'HORIZONTAL'


def image_plane(cam, width, height, aspect_x, aspect_y):
    """(half_width, half_height, shift_x, shift_y) of the image plane at distance 1
    (perspective) or in scene units (orthographic)."""
    if width <= 0 or height <= 0:
        return 0.0, 0.0, 0.0, 0.0      # an empty image; SceneData.validate reports it
    ycor = aspect_y / aspect_x          # height of a pixel relative to its width
    if cam.type == 'ORTHO':
        fitted = cam.ortho_scale        # the fitted dimension, in scene units
    else:
        # AUTO fits sensor_width to the larger image dimension; VERTICAL fits sensor_height.
        sensor = cam.sensor_height if cam.sensor_fit == 'VERTICAL' else cam.sensor_width
        fitted = sensor / cam.lens      # extent of the fitted dimension at distance 1
    if fitted_horizontally(cam, width, height, aspect_x, aspect_y):
        half_width = 0.5 * fitted
        half_height = half_width * ycor * height / width
    else:
        half_height = 0.5 * fitted
        half_width = half_height * width / (ycor * height)
    return half_width, half_height, cam.shift_x * fitted, cam.shift_y * fitted


# Blender's panorama types that Tempera renders, by the core's projection names.
PANORAMAS = {'EQUIRECTANGULAR': 'EQUIRECTANGULAR', 'FISHEYE_EQUIDISTANT': 'FISHEYE_EQUIDISTANT',
             'FISHEYE_EQUISOLID': 'FISHEYE_EQUISOLID', 'MIRRORBALL': 'MIRRORBALL'}


def panorama_settings(ob, cam, width, height, aspect_x, aspect_y):
    """The Camera fields of a panoramic camera."""
    if cam.panorama_type not in PANORAMAS:
        # Another projection would render a different picture: better to stop and say so.
        raise SceneError(f"camera '{ob.name}': the {cam.panorama_type.lower().replace('_', ' ')} "
                         f"panorama is not supported; supported are "
                         f"{', '.join(p.lower().replace('_', ' ') for p in PANORAMAS)}")
    settings = dict(projection=PANORAMAS[cam.panorama_type],
                    half_width=1.0, half_height=1.0, shift_x=cam.shift_x, shift_y=cam.shift_y,
                    longitude_min=cam.longitude_min, longitude_max=cam.longitude_max,
                    latitude_min=cam.latitude_min, latitude_max=cam.latitude_max,
                    fisheye_fov=cam.fisheye_fov, fisheye_lens=cam.fisheye_lens)
    # Cycles fits the equisolid fisheye's sensor to the image like a perspective camera's.
    x_ratio, y_ratio = width * aspect_x, height * aspect_y
    sensor = cam.sensor_height if cam.sensor_fit == 'VERTICAL' else cam.sensor_width
    if fitted_horizontally(cam, width, height, aspect_x, aspect_y):
        settings.update(sensor_width=sensor, sensor_height=sensor * y_ratio / x_ratio)
    else:
        settings.update(sensor_width=sensor * x_ratio / y_ratio, sensor_height=sensor)
    return settings


def focus_distance(ob, dof):
    """Cycles' focal distance: to the focus object (or its bone) along the view axis."""
    target = dof.focus_object
    if target is None:
        return dof.focus_distance
    point = np.array(target.matrix_world, np.float64)[:3, 3]
    if dof.focus_subtarget and target.pose and dof.focus_subtarget in target.pose.bones:
        bone = target.pose.bones[dof.focus_subtarget]
        point = (np.array(target.matrix_world, np.float64) @ np.array(bone.matrix, np.float64))[:3, 3]
    m = np.array(ob.matrix_world, np.float64)
    view = m[:3, 2] / np.linalg.norm(m[:3, 2])
    return abs(float(np.dot(view, m[:3, 3] - point)))


def lens_settings(ob, cam):
    """The Camera fields of Cycles' thin lens; an empty dict without depth of field."""
    dof = cam.dof
    if not dof.use_dof:
        return {}
    fstop = max(dof.aperture_fstop, 1e-5)
    # Cycles: radius = focal length (mm, as metres) / (2 f-stop); orthographic: 1 / (2 f-stop).
    radius = 1.0 / (2 * fstop) if cam.type == 'ORTHO' else cam.lens * 1e-3 / (2 * fstop)
    return dict(aperture_radius=radius, focus_distance=max(focus_distance(ob, dof), 1e-5),
                aperture_ratio=dof.aperture_ratio,
                blades=dof.aperture_blades if dof.aperture_blades >= 3 else 0,
                blade_rotation=dof.aperture_rotation)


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
    render = scene.render
    width, height = render_resolution(render)
    aspect = render.pixel_aspect_x, render.pixel_aspect_y
    if cam.type in ('PERSP', 'ORTHO'):
        half_width, half_height, shift_x, shift_y = image_plane(cam, width, height, *aspect)
        settings = dict(projection='PERSPECTIVE' if cam.type == 'PERSP' else 'ORTHOGRAPHIC',
                        half_width=half_width, half_height=half_height,
                        shift_x=shift_x, shift_y=shift_y)
    elif cam.type == 'PANO':
        settings = panorama_settings(ob, cam, width, height, *aspect)
    else:
        raise SceneError(f"camera '{ob.name}': {cam.type.lower()} cameras are not supported; "
                         f"use a perspective, orthographic or panoramic camera")
    if render.use_multiview:
        log.add(f"camera '{ob.name}': stereoscopy/multiview is not supported; "
                f"rendered from the camera's centre")
    settings.update(lens_settings(ob, cam))
    return Camera(
        to_world=without_scale(ob.matrix_world),
        width=width, height=height,
        clip_start=cam.clip_start, clip_end=cam.clip_end,
        name=ob.name, **settings,
    )
