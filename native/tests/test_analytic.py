"""The path tracer against closed-form answers (in the spirit of pbrt-v4's RadianceMatches).

Tolerances are k standard errors of the estimate, from the render's own per-pixel variance.
"""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import Lobe, Material, SceneError
from tempera.renderer import Renderer, RenderSettings

K_SIGMA = 4.5


def render(data, spp=64, seed=3, threads=2):
    r = Renderer(data, RenderSettings(spp=spp, seed=seed, threads=threads))
    return r.run(), r


def image_mean_and_se(snap, mask=None):
    """Mean over pixels and its standard error, from per-pixel variances (independent pixels)."""
    img, var = snap.image[..., :3], snap.variance
    if mask is not None:
        img, var = img[mask], var[mask]
    img, var = img.reshape(-1, 3), var.reshape(-1, 3)
    return img.mean(axis=0), np.sqrt(var.sum(axis=0)) / len(img)


def test_white_furnace_convex_sphere():
    """A diffuse sphere of albedo a in a uniform environment L reflects exactly a L."""
    a, L = 0.6, 2.0
    data = A.scene([("Sphere", A.uv_sphere(), 0)], [A.diffuse(a)],
                   A.camera((0, -4, 0), (0, 0, 0), size=24, fov_half_tan=0.1), world=(L,) * 3)
    snap, _ = render(data, spp=16)
    centre = snap.image[8:16, 8:16, :3]
    # Exact but for the rare bounce that the smooth shading normal sends below the true
    # surface (it is dropped): a few samples in thousands.
    assert abs(centre.mean() / (a * L) - 1) < 2e-3
    assert np.median(centre) == pytest.approx(a * L, rel=1e-6)


@pytest.mark.parametrize("bounces", [0, 1, 4])
def test_emissive_shell_counts_bounces_like_cycles(bounces):
    """Inside a closed shell of emission E and albedo a, radiance is E sum_{k=0}^{B+1} a^k:
    Cycles' max_bounces B allows B + 1 scatterings, and the last still sees emission."""
    a, E = 0.5, 1.0
    glow = Material("Glow", [Lobe("diffuse", (a,) * 3)], emission=(E,) * 3)
    data = A.scene([("Shell", A.uv_sphere(radius=2, inward=True), 0)], [glow],
                   A.camera((0.3, -0.5, 0.2), (0, 1, 0), size=16), max_bounces=bounces)
    snap, _ = render(data, spp=128)
    mean, se = image_mean_and_se(snap)
    expected = E * sum(a ** k for k in range(bounces + 2))
    assert np.all(np.abs(mean - expected) < K_SIGMA * se + 1e-6), (mean, expected, se)
    # One bounce fewer or more would be far outside the tolerance.
    assert np.all(np.abs(mean - (expected - E * a ** (bounces + 1))) > K_SIGMA * se)


def test_point_light_over_a_plane():
    """Direct light only: L = rho / pi * I / h^2 with I = P / (4 pi) (Cycles' watts)."""
    rho, watts, h = 0.7, 100.0, 2.0
    plane = A.quad((-50, -50, 0), (100, 0, 0), (0, 100, 0))
    cam = A.camera((0, 0, 1.0), (0, 0, 0), size=16, fov_half_tan=0.002, up=(0, 1, 0))
    data = A.scene([("Plane", plane, 0)], [A.diffuse(rho)], cam,
                   lights=[A.point_light((0, 0, h), watts)], max_bounces=0)
    snap, _ = render(data, spp=16)
    expected = rho / math.pi * watts / (4 * math.pi) / h ** 2
    np.testing.assert_allclose(snap.image[..., :3], expected, rtol=2e-4)


@pytest.mark.parametrize("offset", [0.0, 1e5])
@pytest.mark.parametrize("elevation_deg", [60.0, 5.0])
def test_sun_on_a_plane_no_acne_at_grazing_angles_and_large_coordinates(offset, elevation_deg):
    """A sun at elevation e lights a plane with E sin(e): no self-shadowing from the
    surface the shadow ray starts on, at grazing angles and far from the origin."""
    rho, E = 0.5, 3.0
    o = np.array([offset, offset, 0.0])
    plane = A.quad(o + (-1e3, -1e3, 0), (2e3, 0, 0), (0, 2e3, 0))
    cam = A.camera(o + (0, 0, 2.0), o, size=16, fov_half_tan=0.3, up=(0, 1, 0))
    e = math.radians(elevation_deg)
    to_light = np.array([math.cos(e), 0.0, math.sin(e)])
    m = A.look_at(o + to_light, o)          # the sun's -Z points from the light to the plane
    sun = A.Light(name="Sun", kind="sun", to_world=m, color=(1, 1, 1), energy=E, angle=0.0)
    data = A.scene([("Plane", plane, 0)], [A.diffuse(rho)], cam, lights=[sun], max_bounces=0)
    snap, _ = render(data, spp=8)
    expected = rho / math.pi * E * math.sin(e)
    np.testing.assert_allclose(snap.image[..., :3], expected, rtol=1e-4)


def test_glass_sphere_is_invisible_in_a_furnace():
    """Smooth white glass conserves energy exactly: in a uniform environment it vanishes."""
    glass = Material("Glass", [Lobe("glass", (1, 1, 1), roughness=0.0, ior=1.5)])
    data = A.scene([("Ball", A.uv_sphere(), 0)], [glass],
                   A.camera((0, -4, 0), (0, 0, 0), size=16, fov_half_tan=0.3),
                   world=(1, 1, 1), max_bounces=64)
    snap, _ = render(data, spp=16)
    img = snap.image[..., :3]
    assert img.max() <= 1 + 1e-5
    assert img.mean() > 0.999


def test_rough_glossy_furnace_loses_only_multiple_scattering():
    """Single-scattering GGX with F = 1 loses energy only to masking: a white rough sphere in
    a furnace stays between 0.85 and 1 (Heitz 2016 measures ~0.9+ at roughness 0.5)."""
    metal = Material("Metal", [Lobe("glossy", (1, 1, 1), roughness=0.5)])
    data = A.scene([("Ball", A.uv_sphere(), 0)], [metal],
                   A.camera((0, -4, 0), (0, 0, 0), size=16, fov_half_tan=0.15), world=(1, 1, 1))
    snap, _ = render(data, spp=64)
    centre = snap.image[4:12, 4:12, :3]
    assert 0.85 < centre.mean() <= 1.0 + 1e-3


def test_seed_gives_the_same_image_and_threads_do_not_change_it():
    glow = Material("Glow", [Lobe("diffuse", (0.5,) * 3)], emission=(1,) * 3)
    data = A.scene([("Shell", A.uv_sphere(radius=2, inward=True), 0)], [glow],
                   A.camera((0.3, -0.5, 0.2), (0, 1, 0), size=16))
    a, _ = render(data, spp=8, seed=5, threads=2)
    b, _ = render(data, spp=8, seed=5, threads=2)
    c, _ = render(data, spp=8, seed=5, threads=1)
    d, _ = render(data, spp=8, seed=6, threads=2)
    assert np.array_equal(a.image, b.image)
    # PT samples derive from (seed, sample index) alone; only summation order differs.
    np.testing.assert_allclose(a.image, c.image, rtol=1e-5)
    assert not np.array_equal(a.image, d.image)


# -- bad input ---------------------------------------------------------------------------

def box_scene(**kw):
    plane = A.quad((-1, -1, 0), (2, 0, 0), (0, 2, 0))
    return A.scene([("Floor", plane, 0)], [A.diffuse(0.5)],
                   A.camera((0, 0, 2), (0, 0, 0), size=8, up=(0, 1, 0)), **kw)


def test_nan_vertices_name_the_object():
    data = box_scene(world=(1, 1, 1))
    data.positions[1, 2] = np.nan
    with pytest.raises(SceneError, match="Floor"):
        Renderer(data, RenderSettings(spp=1))


def test_degenerate_triangles_are_dropped_with_a_warning():
    data = box_scene(world=(1, 1, 1))
    data.positions = np.concatenate([data.positions, np.zeros((3, 3), np.float32)])
    data.triangles = np.concatenate([data.triangles, [[4, 5, 6]]]).astype(np.int32)
    data.normals = np.concatenate([data.normals, np.zeros((1, 3, 3), np.float32)])
    data.material_ids = np.concatenate([data.material_ids, [0]]).astype(np.int32)
    data.objects.append(("Sliver", 2, 1))
    snap, _ = render(data, spp=4)
    assert any("Sliver" in w and "degenerate" in w for w in data.warnings)
    assert np.isfinite(snap.image).all()


def test_no_lights_gives_a_black_image():
    snap, r = render(box_scene(), spp=4)
    assert not r.scene.has_light
    assert np.array_equal(snap.image[..., :3], np.zeros_like(snap.image[..., :3]))


def test_empty_scene_shows_the_world():
    data = A.scene([], [], A.camera((0, 0, 2), (0, 0, 0), size=8, up=(0, 1, 0)), world=(0.25,) * 3)
    snap, _ = render(data, spp=2)
    np.testing.assert_allclose(snap.image[..., :3], 0.25)


def test_camera_inside_geometry_is_finite():
    glow = Material("Glow", [Lobe("diffuse", (0.8,) * 3)], emission=(2,) * 3)
    data = A.scene([("Ball", A.uv_sphere(radius=1), 0)], [glow],
                   A.camera((0, 0, 0), (0, 1, 0), size=8), world=(1, 1, 1))
    snap, _ = render(data, spp=8)
    assert np.isfinite(snap.image).all() and snap.image[..., :3].min() > 0


def test_zero_area_lamp_is_skipped():
    m = np.eye(4)
    m[:3, 3] = (0, 0, 1)
    lamp = A.Light(name="Flat", kind="area", to_world=m, color=(1, 1, 1), energy=10.0,
                   shape="SQUARE", size=0.0)
    snap, _ = render(box_scene(lights=[lamp]), spp=4)
    assert np.isfinite(snap.image).all()


def test_bad_settings_are_refused():
    for bad in (dict(spp=0), dict(spp=None, time=-1.0), dict(spp=4, algorithm="mmlt"),
                dict(spp=4, threads=-2)):
        with pytest.raises(SceneError):
            Renderer(box_scene(), RenderSettings(**bad))
