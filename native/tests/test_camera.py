"""The camera record (native/src/camera.h): ray generation for every projection, the thin
lens, and clipping, checked against the geometry each convention implies."""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import Camera, SceneError, _core
from tempera.native_scene import camera_record
from tempera.renderer import Renderer, RenderSettings


def record(**fields):
    base = dict(to_world=np.eye(4), width=64, height=32, half_width=0.5, half_height=0.25)
    base.update(fields)
    return camera_record(Camera(**base))


def test_record_fields_are_filled_by_name():
    rec = record(clip_start=0.25, clip_end=40.0, shift_x=0.1, aperture_radius=0.02,
                 focus_distance=3.0, blades=6, projection="ORTHOGRAPHIC")
    assert rec.projection == _core.Projection.ORTHOGRAPHIC
    assert (rec.width, rec.height, rec.blades) == (64, 32, 6)
    assert rec.clip_start == pytest.approx(0.25) and rec.clip_end == pytest.approx(40.0)
    assert rec.shift_x == pytest.approx(0.1) and rec.focus_distance == pytest.approx(3.0)
    with pytest.raises(SceneError, match="unknown projection"):
        record(projection="SPHERICAL")


def test_perspective_ray_starts_at_clip_start_along_the_view_axis():
    rec = record(clip_start=0.5, clip_end=10.0)
    o, d, t_max = rec.generate(0.0, 0.0)         # the top-left corner: off axis
    d = np.array(d)
    cos = -d[2]                                   # the camera looks along -Z
    np.testing.assert_allclose(np.array(o), d * 0.5 / cos, atol=1e-6)
    assert t_max == pytest.approx(9.5 / cos, rel=1e-5)
    np.testing.assert_allclose(d / cos, [-0.5, 0.25, -1.0], atol=1e-6)


def test_thin_lens_rays_meet_on_the_focus_plane():
    rec = record(aperture_radius=0.1, focus_distance=4.0)
    rng = np.random.default_rng(1)
    points, lens = [], []
    for lu, lv in rng.random((200, 2)):
        o, d, _ = rec.generate(10.0, 7.0, lu, lv)
        o, d = np.array(o), np.array(d)
        points.append(o + d * (-4.0 - o[2]) / d[2])
        lens.append(o[:2])
    np.testing.assert_allclose(np.std(points, axis=0), 0, atol=1e-5)
    r = np.linalg.norm(lens, axis=1)
    assert r.max() <= 0.1 + 1e-6 and r.max() > 0.095      # fills the disk of radius 0.1
    # A uniform disk: the fraction inside r/2 is 1/4.
    assert abs(np.mean(r < 0.05) - 0.25) < 0.08


def test_polygonal_aperture_has_its_corners_and_rotation():
    blades, rotation = 5, 0.3
    rec = record(aperture_radius=1.0, focus_distance=2.0, blades=blades, blade_rotation=rotation)
    rng = np.random.default_rng(2)
    xy = np.array([rec.generate(32, 16, u, v)[0][:2] for u, v in rng.random((4000, 2))])
    angle = np.arctan2(xy[:, 1], xy[:, 0])
    radius = np.hypot(xy[:, 0], xy[:, 1])
    # Cycles' polygon: corners at rotation + (k + 1/2) 2 pi / n... its edge midpoints at
    # rotation + k 2 pi / n, where the radius is the inradius cos(pi / n).
    edge = np.abs((angle - rotation + np.pi / blades) % (2 * np.pi / blades) - np.pi / blades)
    near_mid = edge < 0.05
    assert radius[near_mid].max() <= math.cos(np.pi / blades) * 1.002
    assert radius.max() > 0.97


def test_orthographic_rays_are_parallel_and_start_on_the_near_plane():
    rec = record(projection="ORTHOGRAPHIC", half_width=2.0, half_height=1.0, clip_start=0.3,
                 clip_end=5.0)
    o, d, t_max = rec.generate(0.0, 32.0)
    np.testing.assert_allclose(o, [-2.0, -1.0, -0.3], atol=1e-6)
    np.testing.assert_allclose(d, [0, 0, -1], atol=1e-7)
    assert t_max == pytest.approx(4.7)


def test_equirectangular_centre_looks_forward_and_edges_behind():
    rec = record(projection="EQUIRECTANGULAR")
    np.testing.assert_allclose(rec.generate(32.0, 16.0)[1], [0, 0, -1], atol=1e-6)
    np.testing.assert_allclose(rec.generate(0.0, 16.0)[1], [0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(rec.generate(16.0, 16.0)[1], [-1, 0, 0], atol=1e-6)  # left
    np.testing.assert_allclose(rec.generate(32.0, 0.0)[1], [0, 1, 0], atol=1e-6)    # top: up
    # A latitude/longitude range narrows the view.
    narrow = record(projection="EQUIRECTANGULAR", longitude_min=-0.5, longitude_max=0.5,
                    latitude_min=-0.25, latitude_max=0.25)
    d = np.array(narrow.generate(64.0, 32.0)[1])            # bottom-right corner
    assert math.atan2(d[0], -d[2]) == pytest.approx(0.5, abs=1e-5)
    assert math.asin(d[1]) == pytest.approx(-0.25, abs=1e-5)


def test_fisheyes_follow_their_lens_laws():
    fov = math.radians(180)
    rec = record(projection="FISHEYE_EQUIDISTANT", fisheye_fov=fov, width=64, height=64)
    assert rec.generate(0.5, 0.5) is None                    # outside the circle: no ray
    d = np.array(rec.generate(48.0, 32.0)[1])                # half way to the rim: 45 degrees
    assert math.degrees(math.acos(-d[2])) == pytest.approx(45, abs=1e-3) and d[0] > 0
    lens, sensor = 10.5, 36.0
    rec = record(projection="FISHEYE_EQUISOLID", fisheye_fov=fov, fisheye_lens=lens,
                 sensor_width=sensor, sensor_height=sensor, width=64, height=64)
    d = np.array(rec.generate(32.0, 16.0)[1])                # r = 9 mm above the centre
    theta = 2 * math.asin(9.0 / (2 * lens))
    assert math.acos(-d[2]) == pytest.approx(theta, abs=1e-5) and d[1] > 0


def wall_scene(**camera_fields):
    """A diffuse wall 2 m in front of the camera, in a uniform world of radiance 1."""
    cam = A.camera((0, -2, 0), (0, 0, 0), size=8, fov_half_tan=0.2)
    for k, v in camera_fields.items():
        setattr(cam, k, v)
    wall = A.quad((-5, 0, -5), (10, 0, 0), (0, 0, 10))
    return A.scene([("Wall", wall, 0)], [A.diffuse(0.0)], cam, world=(1.0, 1.0, 1.0))


@pytest.mark.parametrize("clip, sees_wall", [
    ((0.1, 100.0), True), ((2.5, 100.0), False), ((0.1, 1.5), False)])
def test_clip_start_and_end_are_honoured(clip, sees_wall):
    data = wall_scene(clip_start=clip[0], clip_end=clip[1])
    snap = Renderer(data, RenderSettings(spp=2, seed=1, threads=1)).run()
    expected = 0.0 if sees_wall else 1.0                     # a black wall, or the world
    np.testing.assert_allclose(snap.image[..., :3], expected, atol=1e-6)


def test_bad_clipping_is_an_error_naming_the_camera():
    with pytest.raises(SceneError, match="camera 'Camera': clip end"):
        wall_scene(clip_start=3.0, clip_end=2.0).validate()


def test_mirror_ball_looks_forward_and_reflects_what_is_behind_at_its_rim():
    rec = record(projection="MIRRORBALL", width=64, height=64)
    np.testing.assert_allclose(rec.generate(32.0, 32.0)[1], [0, 0, -1], atol=1e-6)
    d = np.array(rec.generate(48.0, 32.0)[1])              # right of centre: sees the right
    assert d[0] > 0.5 and abs(d[1]) < 1e-6
    d = np.array(rec.generate(32.0, 0.5)[1])               # near the top rim: behind, up
    assert d[2] > 0.9 and d[1] > 0
    assert rec.generate(1.0, 1.0) is None                  # a corner, off the ball
