"""Motion blur's pieces without Blender: the camera's motion over the shutter time
(native/src/shutter_motion.h), the transform interpolation and time slices of moving
objects (tempera/motion_slices.py), and a moving quad's blur against its exact answer."""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import Camera, motion_slices
from tempera.native_scene import camera_record
from tempera.renderer import Renderer, RenderSettings


def rigid(position, angle_z):
    """A rigid step: position and the quaternion of a turn about z."""
    return [*position, 0.0, 0.0, math.sin(angle_z / 2), math.cos(angle_z / 2)]


def test_camera_moves_and_turns_over_the_shutter():
    cam = Camera(to_world=np.eye(4), width=8, height=8, half_width=0.5, half_height=0.5, clip_start=0.0,
                 shutter=[0.0, 1.0], motion=rigid((0, 0, 0), 0.0) + rigid((1, 0, 0), 0.5) + rigid((2, 0, 0), 1.0))
    rec = camera_record(cam)
    for time, x, angle in ((0.0, 0.0, 0.0), (0.25, 0.5, 0.25), (0.5, 1.0, 0.5), (1.0, 2.0, 1.0)):
        o, d, _ = rec.generate(4.0, 4.0, time=time)   # the centre: along the camera's -Z
        assert o == pytest.approx((x, 0, 0), abs=1e-5)
        assert d == pytest.approx((0, 0, -1), abs=1e-5)
        o, d, _ = rec.generate(8.0, 4.0, time=time)   # the right edge turns with the camera
        expected = np.array([math.cos(angle) * 0.5, math.sin(angle) * 0.5, -1.0])
        assert d == pytest.approx(expected / np.linalg.norm(expected), abs=1e-5)
    with pytest.raises(Exception, match="two or more steps"):
        camera_record(Camera(to_world=np.eye(4), width=8, height=8, half_width=0.5,
                             half_height=0.5, motion=rigid((0, 0, 0), 0.0))).validate()


def test_interpolation_is_linear_in_translation_and_slerps_rotation():
    a, b = np.eye(4), np.eye(4)
    b[:3, 3] = (2, 0, 0)
    c, s = math.cos(1.0), math.sin(1.0)
    b[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) * 2.0    # and a scale of 2
    steps = [motion_slices.decompose(m) for m in (a, b)]
    m = motion_slices.interpolate(steps, 0.5)
    c, s = math.cos(0.5), math.sin(0.5)
    np.testing.assert_allclose(m[:3, 3], (1, 0, 0), atol=1e-12)
    np.testing.assert_allclose(m[:3, :3], np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) * 1.5, atol=1e-12)
    np.testing.assert_allclose(motion_slices.interpolate(steps, 1.0), b, atol=1e-12)


def moving_quad_scene(shift=4.0, emission=None):
    """A white diffuse quad (1 x 8) under a white world the camera does not see, moving by
    `shift` along x over the shutter, seen from above by an orthographic camera."""
    from tempera import Material, World
    cam = A.camera((0, 0, 5), (0, 0, 0), size=64, up=(0, 1, 0))
    cam.projection, cam.half_width, cam.half_height = "ORTHOGRAPHIC", 4.0, 4.0
    cam.shutter = np.linspace(0, 1, 256).tolist()      # a box shutter
    quad = A.quad((-0.5 - shift / 2, -4, 0), (1, 0, 0), (0, 8, 0))
    material = A.diffuse(0.5) if emission is None else Material("Lamp", [], emission=(emission,) * 3)
    world = World(color=(1.0, 1.0, 1.0), visible_camera=False)
    data = A.scene([("Quad", quad, 0)], [material], cam, world=world, max_bounces=0)
    end = np.eye(4)
    end[0, 3] = shift
    data.object_motion = [("Quad", np.eye(4), np.stack([np.eye(4), end]))]
    return data


def x_moments(img):
    """Total, mean and variance along x (scene units) of the image's red channel."""
    w = img[..., 0].sum(axis=0)
    x = ((np.arange(img.shape[1]) + 0.5) / img.shape[1] - 0.5) * 8.0
    total = w.sum()
    mean = (w * x).sum() / total
    return total, mean, (w * (x - mean) ** 2).sum() / total


def test_a_moving_quad_blurs_into_its_exact_trapezoid():
    """Radiance 0.5 wherever the quad is (lit by the white world, exactly: no noise), so the
    image is 0.5 x the time the quad covers each point: its box convolved with the motion's.
    Its total is the quad's, its mean the motion's midpoint, its variance 16/12 + 1/12 (plus
    the pixel filter's 0.42 px squared); the 32 slices' stepping stays far below 1%."""
    snap = Renderer(moving_quad_scene(), RenderSettings(spp=128, seed=1)).run()
    total, mean, var = x_moments(snap.image)
    static_total, _, static_var = x_moments(Renderer(moving_quad_scene(shift=0.0),
                                                     RenderSettings(spp=16, seed=1)).run().image)
    expected_var = 16 / 12 + static_var
    print(total / static_total, mean, var, expected_var)
    assert total == pytest.approx(static_total, rel=0.01)      # noise: 0.3% (Bernoulli coverage)
    assert abs(mean) < 0.008
    assert var == pytest.approx(expected_var, rel=5e-3)
    assert static_var == pytest.approx(1 / 12 + (0.42 / 8) ** 2, rel=0.05)


def test_a_moving_emitter_is_not_moved_and_warned():
    data = moving_quad_scene(emission=1.0)
    snap = Renderer(data, RenderSettings(spp=4, seed=1)).run()
    assert any("'Quad': a moving emitter" in w for w in data.warnings)
    assert data.motion_slices is None
    still = moving_quad_scene(emission=1.0)
    still.object_motion = []
    np.testing.assert_allclose(snap.image, Renderer(still, RenderSettings(spp=4, seed=1)).run().image)


def test_data_passes_see_a_moving_object_at_mid_shutter():
    """The pass tracer's camera rays carry no shutter time: they trace the time slice at
    mid-shutter (the quad centred, 1 of the 8 units wide), not every slice's copy at once
    (the whole 5-unit sweep)."""
    from tempera.native_scene import NativeScene
    from tempera.passes import trace_passes
    data = moving_quad_scene()
    data.light_paths = {"film_transparent": True}
    data.object_pass_index = {"Quad": 7}
    passes = trace_passes(NativeScene(data), samples=4)
    alpha = passes["Alpha"][..., 0]
    columns = alpha.mean(axis=0)
    assert columns.sum() / len(columns) == pytest.approx(1 / 8, abs=0.01)
    assert columns[len(columns) // 2] == pytest.approx(1.0, abs=0.01)
    # The slice's copy is the quad's: its Object Index.
    assert (passes["IndexOB"][..., 0][alpha > 0.99] == 7).all()
