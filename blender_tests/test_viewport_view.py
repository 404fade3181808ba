"""The 3D view's camera: the free view's projection against Blender's camera math, the
camera view's frame extended to the region, borders and the resolution divider.

A RegionView3D exists only with a window, so the free view is fed the attributes it reads
(view_matrix, is_perspective, view_distance; the space's lens and clipping) with real
mathutils values; Blender's viewport projection is a camera whose sensor is doubled
(BKE_camera_params_from_view3d: zoom 2 on a 36 mm sensor), which the scene camera's own
export checks here.
"""
import math
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from mathutils import Matrix

from addon.export.camera import export_camera
from addon.export.warning_log import WarningLog
from addon.viewport_view import crop, divided, extend_to_region, free_view


@pytest.fixture
def startup():
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    return scene


def test_a_free_view_is_a_camera_with_half_the_lens(startup):
    camera_ob = startup.camera
    camera_ob.data.lens, camera_ob.data.sensor_width, camera_ob.data.sensor_fit = 25.0, 36.0, 'AUTO'
    camera_ob.data.clip_start, camera_ob.data.clip_end = 0.1, 100.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    reference = export_camera(startup, depsgraph, WarningLog())
    rv3d = SimpleNamespace(view_matrix=camera_ob.matrix_world.inverted(), is_perspective=True,
                           view_distance=10.0)
    space = SimpleNamespace(lens=50.0, clip_start=0.1, clip_end=100.0)
    view = free_view(rv3d, space, 64, 48)
    assert view.projection == 'PERSPECTIVE'
    assert view.half_width == pytest.approx(reference.half_width)
    assert view.half_height == pytest.approx(reference.half_height)
    np.testing.assert_allclose(view.to_world, reference.to_world, atol=1e-6)
    # 50 mm in the viewport: about 71.5 degrees across the wider side.
    assert math.degrees(2 * math.atan(view.half_width)) == pytest.approx(71.5, abs=0.1)
    # A portrait region fits the sensor to its height instead.
    tall = free_view(rv3d, space, 48, 64)
    assert tall.half_height == pytest.approx(view.half_width)


def test_an_orthographic_view_spans_its_distance(startup):
    rv3d = SimpleNamespace(view_matrix=Matrix.Translation((0, 0, -5)), is_perspective=False,
                           view_distance=4.0)
    space = SimpleNamespace(lens=50.0, clip_start=0.1, clip_end=1000.0)
    view = free_view(rv3d, space, 100, 50)
    assert view.projection == 'ORTHOGRAPHIC'
    assert view.half_width == pytest.approx(4.0 * 36.0 / 50.0)      # dist * sensor / lens
    assert view.half_height == pytest.approx(view.half_width / 2)
    # The rays start behind the view point, so nothing between it and the eye is cut.
    assert view.to_world[2, 3] == pytest.approx(5.0 + 500.0)


def test_crop_and_extend_keep_the_image_plane(startup):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    camera = export_camera(startup, depsgraph, WarningLog())

    def plane_x(cam, px):   # where pixel column px's left edge lies on the image plane
        return cam.shift_x - cam.half_width + 2.0 * cam.half_width * px / cam.width

    cropped, placement = crop(camera, 16, 12, 48, 36)
    assert (placement.width, placement.height) == (32, 24)
    assert plane_x(cropped, 0) == pytest.approx(plane_x(camera, 16))
    assert plane_x(cropped, 32) == pytest.approx(plane_x(camera, 48))
    # The frame at region pixels [10, 74) of a 100-wide region: the region sees beyond it.
    wide = extend_to_region(camera, (10, 0, 74, 48), 100, 48)
    assert plane_x(wide, 10) == pytest.approx(plane_x(camera, 0))
    assert plane_x(wide, 74) == pytest.approx(plane_x(camera, 64))
    small = divided(camera, 4)
    assert (small.width, small.height) == (16, 12) and small.half_width == camera.half_width
