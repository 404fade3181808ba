"""Cycles' Light Paths settings in the core (native/src/light_paths.h): per-type bounce
limits, clamping, ray visibility per triangle, holdout, a lamp's Cast Shadow, and the film's
alpha (tempera.passes). Closed-form answers; tolerances are standard errors of the render."""
import numpy as np
import pytest

import analytic_scenes as A
from tempera import Lobe, Material, _core
from tempera.native_scene import NativeScene
from tempera.passes import trace_passes
from tempera.renderer import Renderer, RenderSettings
from test_analytic import image_mean_and_se as mean_and_se

K_SIGMA = 4.5


def render(data, spp=64, seed=3):
    r = Renderer(data, RenderSettings(spp=spp, seed=seed, threads=2))
    return r.run()


def shell(lobe_kind, bounces=8, **light_paths):
    """Inside a closed emissive shell of albedo a: E sum_k a^k over the allowed scatterings."""
    glow = Material("Glow", [Lobe(lobe_kind, (0.5,) * 3)], emission=(1.0,) * 3)  # Lambert; a mirror
    data = A.scene([("Shell", A.uv_sphere(radius=2, inward=True), 0)], [glow],
                   A.camera((0.3, -0.5, 0.2), (0, 1, 0), size=16), max_bounces=bounces)
    data.light_paths = dict(light_paths)
    return data


@pytest.mark.parametrize("kind, field", [("diffuse", "diffuse_bounces"),
                                         ("glossy", "glossy_bounces")])
@pytest.mark.parametrize("limit", [0, 2])
def test_a_per_type_limit_stops_paths_like_max_bounces(kind, field, limit):
    """Cycles' diffuse (glossy) limit N allows N + 1 scatterings of that type, as Max
    Bounces does: the shell's answer is E sum_{k=0}^{N+1} a^k, whatever Max Bounces is."""
    snap = render(shell(kind, bounces=8, **{field: limit}), spp=128)
    mean, se = mean_and_se(snap)
    expected = sum(0.5 ** k for k in range(limit + 2))
    assert np.all(np.abs(mean - expected) < K_SIGMA * se + 1e-6), (mean, expected, se)
    # Negative control: without the limit the shell is far brighter.
    assert np.all(np.abs(mean - sum(0.5 ** k for k in range(10))) > K_SIGMA * se)


def test_a_limit_on_another_type_changes_nothing():
    """Glossy and transmission limits of 0 leave a diffuse shell's paths as they are: the
    same image as without them, sample for sample, and the closed form E (1 + a + a^2).
    (The core is 2e-4 low on this tessellated shell at Max Bounces 1 with or without the
    limits: -1.1e-4 relative, mean of 6 seeds at 128 spp, SE 2e-5; hence the allowance.)"""
    snap = render(shell("diffuse", bounces=1, glossy_bounces=0, transmission_bounces=0), spp=64)
    unlimited = render(shell("diffuse", bounces=1), spp=64)
    np.testing.assert_array_equal(snap.image, unlimited.image)
    mean, se = mean_and_se(snap)
    assert np.all(np.abs(mean - 1.75) < K_SIGMA * se + 5e-4), (mean, se)


def test_clamping_caps_each_contribution():
    """Clamp Direct caps what the camera sees: emission 1 per channel (sum 3) under a limit
    of 1.5 is 0.5 per channel. Clamp Indirect near 0 leaves direct light alone: the shell's
    answer drops from E sum a^k (k <= 9) to E (1 + a), the unclamped direct part."""
    black = Material("Glow", [], emission=(1.0,) * 3)
    data = A.scene([("Shell", A.uv_sphere(radius=2, inward=True), 0)], [black],
                   A.camera((0.3, -0.5, 0.2), (0, 1, 0), size=16), max_bounces=0)
    data.light_paths = {"clamp_direct": 1.5}
    np.testing.assert_allclose(render(data, spp=4).image[..., :3], 0.5, rtol=1e-6)
    snap = render(shell("diffuse", bounces=8, clamp_indirect=1e-7), spp=128)
    mean, se = mean_and_se(snap)
    assert np.all(np.abs(mean - 1.5) < K_SIGMA * se + 1e-4), (mean, se)
    snap = render(shell("diffuse", bounces=8), spp=64)
    assert np.all(mean_and_se(snap)[0] > 1.9)


def blocker_scene(flags=None, cast_shadow=True, holdout=0.0, film_transparent=False):
    """A lit floor, a small quad between it and a point lamp (its shadow), seen from above."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    blocker = A.quad((-0.8, -0.8, 1), (1.6, 0, 0), (0, 1.6, 0))
    light = A.point_light((0, 0, 2), 400.0)
    light.cast_shadow = cast_shadow
    mats = [A.diffuse(0.8, "floor"), A.diffuse(0.8, "blocker")]
    mats[1].holdout = holdout
    data = A.scene([("Floor", floor, 0), ("Blocker", blocker, 1)], mats,
                   A.camera((0, 0, 6), (0, 0, 0), size=24, fov_half_tan=0.45),
                   lights=[light], world=(0.5, 0.5, 0.5))
    if flags is not None:
        data.triangle_flags = np.array([_core.TRI_DEFAULT] * 2 + [flags] * 2, np.uint8)
    data.light_paths = {"film_transparent": film_transparent}
    return data


CENTRE = (slice(10, 14), slice(10, 14))


def test_hidden_from_the_camera_but_casting_its_shadow():
    """Camera visibility off: the camera sees the floor through it, in its shadow (the
    floor's centre is lit only by the grey world bounced: far darker than when it is gone)."""
    base = render(blocker_scene(), spp=32).image[CENTRE]
    hidden = render(blocker_scene(flags=_core.TRI_DEFAULT & ~_core.TRI_VISIBLE_CAMERA), spp=32)
    gone = render(blocker_scene(flags=_core.TRI_DEFAULT & ~_core.TRI_VISIBLE_CAMERA
                                & ~_core.TRI_VISIBLE_SHADOW), spp=32)
    shadowed = hidden.image[CENTRE][..., :3].mean()
    lit = gone.image[CENTRE][..., :3].mean()
    # The blocker seen from above is lit by the lamp: it differs from the shadowed floor.
    assert abs(base[..., :3].mean() - shadowed) > 0.1 * shadowed
    assert lit > 5 * shadowed, (lit, shadowed)


def test_a_lamp_without_cast_shadow_lights_through_the_blocker():
    hidden = _core.TRI_DEFAULT & ~_core.TRI_VISIBLE_CAMERA
    no_shadow = render(blocker_scene(flags=hidden, cast_shadow=False), spp=32).image[CENTRE]
    gone = render(blocker_scene(flags=hidden & ~_core.TRI_VISIBLE_SHADOW), spp=32).image[CENTRE]
    assert no_shadow[..., :3].mean() == pytest.approx(gone[..., :3].mean(), rel=0.05)


def test_transparent_shadows_pass_a_blocker_that_casts_none():
    """With a transparent material in the scene, shadow rays take closest hits surface by
    surface; a blocker with Shadow off is passed there as in the occlusion query, and one
    with Shadow on still tints the light by its transparency. (A black world and one bounce:
    the floor then sees the lamp alone, whatever the blocker's material.)"""
    from tempera import World
    hidden = _core.TRI_DEFAULT & ~_core.TRI_VISIBLE_CAMERA

    def floor_centre(flags, transparent, **light_paths):
        data = blocker_scene(flags=flags)
        data.world, data.max_bounces = World(color=(0.0, 0.0, 0.0)), 1
        data.light_paths.update(light_paths)
        if transparent:
            data.materials[1] = Material("blocker", [Lobe("transparent", (0.5,) * 3)])
        return render(data, spp=32).image[CENTRE][..., :3].mean()

    lit = floor_centre(hidden & ~_core.TRI_VISIBLE_SHADOW, transparent=False)  # occlusion query
    assert floor_centre(hidden & ~_core.TRI_VISIBLE_SHADOW, transparent=True) == pytest.approx(lit, rel=1e-3)
    # Negative control: casting its shadow, the half-transparent blocker lets half through.
    assert floor_centre(hidden, transparent=True) == pytest.approx(0.5 * lit, rel=0.03)
    # Transparent Max Bounces 0 (Cycles' limit for shadow rays too): the shadow is opaque.
    assert floor_centre(hidden, transparent=True, transparent_bounces=0) < 1e-3 * lit


def test_shadow_casters_move_with_motion_blur():
    """A moving blocker's shadow is blurred over the shutter when another object casts no
    shadow (occlusion rays then test a casters-only BVH per time slice): the same image as
    without that object's flag. A static casters-only BVH would hold the blocker at every
    slice at once and darken the whole swept band."""
    def scene(other_casts):
        data = blocker_scene()
        data.camera.shutter = np.linspace(0, 1, 256).tolist()
        end = np.eye(4)
        end[0, 3] = 1.2
        data.object_motion = [("Blocker", np.eye(4), np.stack([np.eye(4), end]))]
        # The floor hidden from shadow rays: nothing it could shadow, only the BVH changes.
        floor = _core.TRI_DEFAULT if other_casts else _core.TRI_DEFAULT & ~_core.TRI_VISIBLE_SHADOW
        data.triangle_flags = np.array([floor] * 2 + [_core.TRI_DEFAULT] * 2, np.uint8)
        return render(data, spp=32).image[..., :3]

    plain, sliced = scene(True), scene(False)
    band = (slice(8, 16), slice(8, 20))
    assert sliced[band].mean() == pytest.approx(plain[band].mean(), rel=0.03)


def test_transparent_film_holds_out_the_background_and_alpha_follows():
    """Film > Transparent: the world seen directly is gone from the colour and alpha is 0
    there; the floor is opaque. It still lights the scene."""
    data = blocker_scene(film_transparent=True)
    # A camera that sees past the floor's edge.
    data.camera = A.camera((0, 0, 3), (0, 0, 0), size=24, fov_half_tan=1.0)
    snap = render(data, spp=16)
    passes = trace_passes(NativeScene(data), samples=8)
    alpha = passes["Alpha"][..., 0]
    assert alpha[12, 12] == 1.0 and alpha[0, 0] == 0.0
    assert np.all(snap.image[0, 0, :3] == 0.0)
    # Negative control: an opaque film sees the grey world in the corner, alpha 1.
    data = blocker_scene()
    data.camera = A.camera((0, 0, 3), (0, 0, 0), size=24, fov_half_tan=1.0)
    assert render(data, spp=4).image[0, 0, :3].min() > 0.4
    assert trace_passes(NativeScene(data), samples=2)["Alpha"].min() == 1.0


def test_holdout_material_and_object_cut_alpha():
    for data in (blocker_scene(holdout=1.0),
                 blocker_scene(flags=_core.TRI_DEFAULT | _core.TRI_HOLDOUT)):
        if data.materials[1].holdout:
            data.materials[1] = Material("holdout", [], holdout=1.0)
        snap = render(data, spp=8)
        alpha = trace_passes(NativeScene(data), samples=4)["Alpha"][..., 0]
        assert np.all(alpha[CENTRE] == 0.0) and alpha[2, 2] == 1.0
        assert np.all(snap.image[CENTRE][..., :3] == 0.0)


def test_data_passes_see_the_first_surface():
    data = blocker_scene()
    passes = trace_passes(NativeScene(data), samples=4)
    # The camera at z = 6 looks down: the blocker's top at depth 5, the floor at 6.
    assert passes["Depth"][12, 12, 0] == pytest.approx(5.0, rel=1e-4)
    assert passes["Depth"][4, 4, 0] == pytest.approx(6.0, rel=1e-4)
    assert passes["Depth"][0, 0, 0] == 1e10  # the world: Cycles' background depth
    np.testing.assert_allclose(passes["Normal"][12, 12], (0, 0, 1), atol=1e-5)
    assert passes["Position"][12, 12, 2] == pytest.approx(1.0, abs=1e-4)
    np.testing.assert_allclose(passes["Denoising Albedo"][12, 12], (0.8,) * 3, atol=1e-6)


def test_film_exposure_scales_the_image():
    """Film > Exposure multiplies every path's radiance (after clamping)."""
    data = shell("diffuse", bounces=2)
    base = render(data, spp=8).image[..., :3]
    data = shell("diffuse", bounces=2, exposure=2.5)
    np.testing.assert_allclose(render(data, spp=8).image[..., :3], 2.5 * base, rtol=1e-5)


def test_first_surface_light_and_colour_passes():
    """Emit (what the camera sees emitted), Env (the world it sees) and the Color passes
    (the first surface's lobe colours by type), averaged over each pixel's samples."""
    data = blocker_scene()
    data.camera = A.camera((0, 0, 3), (0, 0, 0), size=24, fov_half_tan=1.0)
    passes = trace_passes(NativeScene(data), samples=4)
    np.testing.assert_allclose(passes["DiffCol"][12, 12], (0.8,) * 3, atol=1e-6)
    np.testing.assert_allclose(passes["GlossCol"][12, 12], 0.0, atol=1e-7)
    np.testing.assert_allclose(passes["Env"][0, 0], (0.5,) * 3, atol=1e-6)
    np.testing.assert_allclose(passes["Env"][12, 12], 0.0, atol=1e-7)
    shell_passes = trace_passes(NativeScene(shell("diffuse")), samples=2)
    np.testing.assert_allclose(shell_passes["Emit"], 1.0, atol=1e-6)
