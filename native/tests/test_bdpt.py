"""Bidirectional path tracing (--algorithm bdpt): its MIS weights, its strategies against
each other, and its image against the path tracer's on scenes without Blender.

Image comparisons use the per-pixel variances both renders report: the difference of the
two image means (over all pixels, per channel) is normal with a variance the sum of both
renders' mean variances (splatting correlates neighbouring pixels: the snapshot's
correlation kernel enlarges it), and must lie within 4.5 standard errors.
"""
import copy

import numpy as np
import pytest

import analytic_scenes as A
import mlt_scenes as M
from tempera import Light, Lobe, Material, _core
from tempera.metrics import sum_variance
from tempera.renderer import Renderer, RenderSettings

Z = 4.5


def render(data, algorithm="bdpt", spp=32, seed=1, **kw):
    return Renderer(copy.deepcopy(data), RenderSettings(algorithm=algorithm, spp=spp, seed=seed,
                                                        threads=2, batch=1024, **kw)).run()


def mean_and_se(snap):
    pixels = snap.image.shape[0] * snap.image.shape[1]
    mean = snap.image[..., :3].astype(np.float64).mean(axis=(0, 1))
    se = np.sqrt(sum_variance(snap.variance, snap.correlation)) / pixels
    return mean, se


def z_scores(a, b):
    (ma, sa), (mb, sb) = mean_and_se(a), mean_and_se(b)
    return (ma - mb) / np.sqrt(sa ** 2 + sb ** 2), ma, mb


def assert_same_mean(a, b, what):
    z, ma, mb = z_scores(a, b)
    assert np.all(np.abs(z) < Z), f"{what}: means {ma} vs {mb}, z {z}"
    return z


# --- MIS weights --------------------------------------------------------------------------

def random_path(rng, k):
    pL = np.exp(rng.normal(0.0, 3.0, k + 1))
    pC = np.exp(rng.normal(0.0, 3.0, k + 1))
    zero = rng.random(k + 1) < 0.1         # a density that cannot produce the vertex
    pC[zero & (rng.random(k + 1) < 0.5)] = 0.0
    delta = (rng.random(k + 1) < 0.25).astype(np.uint8)
    delta[0] = delta[k] = 0
    return pL, pC, delta, float(np.exp(rng.normal(0.0, 3.0))), bool(rng.random() < 0.8), bool(rng.random() < 0.8)


@pytest.mark.parametrize("mis", ["power", "balance"])
def test_mis_weights_sum_to_one_on_random_paths_of_every_length(mis):
    rng = np.random.default_rng(5)
    checked = 0
    for k in range(1, 17):
        for _ in range(200):
            pL, pC, delta, pnee, hittable, connectable = random_path(rng, k)
            w = np.array(_core.bdpt_mis_weights(pL, pC, delta, pnee, hittable, connectable, mis))
            assert np.all(w >= 0) and np.all(np.isfinite(w))
            if w.sum() == 0:  # no strategy can produce the path (every density zero)
                continue
            assert abs(w.sum() - 1.0) < 1e-9, (k, w, pL, pC, delta)
            checked += 1
            # A strategy that cannot connect (a delta endpoint) has no weight.
            for s in range(1, k):
                if delta[s] or (s > 1 and delta[s - 1]):
                    assert w[s] == 0.0
            if k > 1 and not hittable:
                assert w[0] == 0.0
            if not connectable or delta[k - 1]:
                assert w[k] == 0.0
    assert checked > 2500


def test_mis_weights_survive_densities_beyond_double_range():
    """Scaling every density by c scales every strategy's density by c^(k+1): the weights
    stay the same even where the products overflow (the log-space path)."""
    rng = np.random.default_rng(8)
    for k in (3, 9, 40):
        pL, pC, delta, pnee, hittable, connectable = random_path(rng, k)
        base = _core.bdpt_mis_weights(pL, pC, delta, pnee, hittable, connectable, "power")
        for c in (1e150, 1e-150):
            scaled = _core.bdpt_mis_weights(pL * c, pC * c, delta, pnee * c, hittable, connectable, "power")
            assert scaled == pytest.approx(base, rel=1e-9, abs=1e-12)


def test_mis_weights_follow_the_densities():
    """Two strategies of a 2-segment path whose densities differ by 3: the power heuristic
    gives them 9:1, the balance heuristic 3:1 (negative control for a normalised-anything
    implementation that ignores the densities)."""
    # s = 0: pC0 pC1 pC2; s = 1: pnee pC1 pC2; s = 2 (t = 1): pL0 pL1 pC2.
    pL, pC = np.array([1.0, 1.0, 1.0]), np.array([3.0, 1.0, 1.0])
    delta = np.zeros(3, np.uint8)
    w = _core.bdpt_mis_weights(pL, pC, delta, 1.0, True, False, "power")
    assert w == pytest.approx([0.9, 0.1, 0.0])
    w = _core.bdpt_mis_weights(pL, pC, delta, 1.0, True, False, "balance")
    assert w == pytest.approx([0.75, 0.25, 0.0])
    # With light tracing possible as well: pL0 pL1 = 1.
    w = _core.bdpt_mis_weights(pL, pC, delta, 1.0, True, True, "balance")
    assert w == pytest.approx([0.6, 0.2, 0.2])


# --- images -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def box():
    return M.cornell_box(size=24, max_bounces=4)


@pytest.fixture(scope="module")
def box_pt(box):
    return render(box, "pt", spp=64)


def test_bdpt_matches_pt_on_a_diffuse_box(box, box_pt):
    snap = render(box, spp=32)
    assert np.isfinite(snap.image).all()
    assert_same_mean(snap, box_pt, "bdpt vs pt")
    # The per-pixel errors are what the noise predicts (no misplaced light).
    diff = snap.image[..., :3] - box_pt.image[..., :3]
    var = snap.variance + box_pt.variance
    assert np.mean(diff ** 2) < 1.5 * np.mean(var)


@pytest.mark.parametrize("strategies", ["light_tracing", "camera_hits"])
def test_each_strategy_family_alone_matches_pt(box, box_pt, strategies):
    """On a diffuse box lit by an emissive quad, light tracing alone (t = 1) and the camera
    subpath's own hits alone (s = 0) can each carry all the light: each is unbiased."""
    snap = render(box, spp=48, bdpt_strategies=strategies)
    assert_same_mean(snap, box_pt, strategies)


def test_strategy_images_sum_to_the_image(box):
    settings = dict(spp=16, strategy_images=True)
    data = copy.deepcopy(box)
    data.max_bounces = 2       # paths of at most 4 segments: all in the strategy images
    r = Renderer(data, RenderSettings(algorithm="bdpt", seed=3, threads=1, batch=512, **settings))
    snap = r.run()
    images = r.strategy_images()
    assert len(images) == 20 and all(np.isfinite(v).all() for v in images.values())
    total = sum(images.values()).astype(np.float64).mean(axis=(0, 1))
    mean, se = mean_and_se(snap)
    assert np.all(np.abs(total - mean) < Z * se + 1e-3 * mean), (total, mean)
    # Every length contributes, and light tracing carries a real share of it.
    assert images[(2, 1)].mean() > 0 and images[(0, 2)].mean() > 0 and images[(1, 2)].mean() > 0
    assert all(images[(s, 6 - s)].max() == 0 for s in range(6))  # 5 segments: beyond B = 2


def test_bdpt_matches_pt_with_lamps():
    """Every lamp type through the light subpath's emission sampling: a soft spot, a point
    lamp, an area disk with spread, a sun with an angle, over a diffuse floor and a wall."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    wall = A.quad((-2, 1, 0), (0, 0, 2), (4, 0, 0))
    def lamp(kind, pos, **kw):
        m = np.eye(4)
        m[:3, 3] = pos
        return Light(name=kind, kind=kind, to_world=m, color=(1, 1, 1), **kw)
    tilt = np.eye(4)
    tilt[:3, :3] = [[1, 0, 0], [0, np.cos(0.5), -np.sin(0.5)], [0, np.sin(0.5), np.cos(0.5)]]
    lights = [lamp("spot", (0.5, 0, 1.2), energy=60.0, radius=0.1, spot_size=0.9, spot_blend=0.3),
              lamp("point", (-0.8, 0.2, 0.8), energy=20.0, radius=0.0, soft_falloff=False),
              lamp("area", (0, -0.5, 1.5), energy=30.0, shape="DISK", size=0.4, spread=1.2),
              Light(name="sun", kind="sun", to_world=tilt, color=(1, 0.9, 0.8), energy=1.5, angle=0.1)]
    data = A.scene([("floor", floor, 0), ("wall", wall, 0)], [A.diffuse(0.7)],
                   A.camera((0.0, -2.5, 1.5), (0, 0, 0.4), size=24, fov_half_tan=0.6),
                   lights=lights, max_bounces=3)
    pt = render(data, "pt", spp=64)
    assert_same_mean(render(data, spp=32), pt, "mis")
    # Light tracing alone, where it can carry all the light: a soft-falloff lamp's light
    # subpaths only serve paths that meet a delta vertex first (path_pdfs.h), so here the
    # spot is a sphere lamp.
    data.lights[0].soft_falloff = False
    pt = render(data, "pt", spp=64)
    assert_same_mean(render(data, spp=32, bdpt_strategies="light_tracing"), pt, "light tracing")


@pytest.mark.parametrize("soft", [False, True])
def test_glass_caustic_matches_pt(soft):
    """A glass ball over a floor under a small lamp: the caustic comes through delta
    vertices, which only light tracing and the camera's own hits can produce. Compared by
    image regions too: a soft lamp's disk once lit the shadow's edge 40% wrong while the
    whole image's mean stayed within 1%."""
    ball = A.uv_sphere(0.3, center=(0, 0, 0.6), rings=24, segments=48)
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    glass = Material("glass", [Lobe("glass", (1, 1, 1), roughness=0.0, ior=1.5)])
    m = np.eye(4)
    m[:3, 3] = (0, 0, 1.6)
    if soft:
        lamp = Light(name="spot", kind="spot", to_world=m, color=(1, 1, 1), energy=40.0,
                     radius=0.2, soft_falloff=True, spot_size=0.8, spot_blend=0.2)
    else:
        lamp = Light(name="area", kind="area", to_world=m, color=(1, 1, 1), energy=40.0,
                     shape="SQUARE", size=0.3)
    data = A.scene([("ball", ball, 0), ("floor", floor, 1)], [glass, A.diffuse(0.8)],
                   A.camera((0.0, -1.8, 1.4), (0, 0, 0.2), size=24, fov_half_tan=0.6),
                   lights=[lamp], max_bounces=6)
    pt = render(data, "pt", spp=256)
    snap = render(data, spp=32)
    assert_same_mean(snap, pt, "caustic")
    # 6 x 6 regions of the floor below the ball (the lower half of the image).
    def regions(x):
        return x[12:, :].reshape(2, 6, 6, 4, -1).sum(axis=(1, 3))
    d = regions(snap.image[..., :3] - pt.image[..., :3])
    # Neighbouring pixels share splats: a region's variance is its pixels' times the sum of
    # the correlation kernel.
    var = regions(snap.variance + pt.variance) * float(snap.correlation.sum())
    assert np.all(np.abs(d) < Z * np.sqrt(var) + 1e-6), d / np.sqrt(var)


def test_a_constant_world_that_is_no_light_matches_pt():
    """A grey world that next-event estimation does not sample: only the camera's own
    hits (s = 0) can carry it, with weight 1 (it was once weighted 0, 15% dark on the
    lamps scene)."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    wall = A.quad((-2, 1, 0), (0, 0, 2), (4, 0, 0))
    data = A.scene([("floor", floor, 0), ("wall", wall, 0)], [A.diffuse(0.7)],
                   A.camera((0.0, -2.5, 1.5), (0, 0, 0.4), size=16, fov_half_tan=0.6),
                   lights=[A.point_light((0, 0, 1), 20.0)], world=(0.3, 0.3, 0.3), max_bounces=3)
    assert_same_mean(render(data, spp=16), render(data, "pt", spp=32), "grey world")


@pytest.mark.parametrize("camera", [dict(projection="ORTHOGRAPHIC", half_width=1.5, half_height=1.5),
                                    dict(aperture_radius=0.05, focus_distance=2.5),
                                    dict(projection="FISHEYE_EQUIDISTANT")])
def test_cameras_light_tracing_cannot_reach_match_pt(camera):
    """Orthographic, thin-lens and panoramic cameras have no t = 1 connection here: the
    other strategies' weights must cover its share (a sun and a point lamp)."""
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    wall = A.quad((-2, 1, 0), (0, 0, 2), (4, 0, 0))
    data = A.scene([("floor", floor, 0), ("wall", wall, 0)], [A.diffuse(0.7)],
                   A.camera((0.0, -2.5, 1.5), (0, 0, 0.4), size=16, fov_half_tan=0.6),
                   lights=[A.point_light((0, 0, 1), 20.0)], max_bounces=3)
    for k, v in camera.items():
        setattr(data.camera, k, v)
    assert_same_mean(render(data, spp=16), render(data, "pt", spp=32), str(camera))


def test_sun_with_and_without_angle_matches_pt():
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    wall = A.quad((-2, 1, 0), (0, 0, 2), (4, 0, 0))
    tilt = np.eye(4)
    tilt[:3, :3] = [[1, 0, 0], [0, np.cos(0.5), -np.sin(0.5)], [0, np.sin(0.5), np.cos(0.5)]]
    for angle in (0.0, 0.2):
        sun = Light(name="sun", kind="sun", to_world=tilt, color=(1, 1, 1), energy=2.0, angle=angle)
        data = A.scene([("floor", floor, 0), ("wall", wall, 0)], [A.diffuse(0.7)],
                       A.camera((0.0, -2.5, 1.5), (0, 0, 0.4), size=16, fov_half_tan=0.6),
                       lights=[sun], max_bounces=3)
        pt = render(data, "pt", spp=32)
        assert_same_mean(render(data, spp=16), pt, f"sun {angle}")
        assert_same_mean(render(data, spp=16, bdpt_strategies="light_tracing"), pt, f"sun {angle}, light tracing")


@pytest.mark.parametrize("bounces", [0, 1])
def test_max_bounces_zero_and_one_match_pt(box, bounces):
    data = copy.deepcopy(box)
    data.max_bounces = bounces
    pt = render(data, "pt", spp=64)
    snap = render(data, spp=32)
    assert_same_mean(snap, pt, f"max_bounces {bounces}")


def test_extremes_are_finite_and_deterministic():
    black = render(M.black(size=8), spp=4)
    assert np.all(black.image[..., :3] == 0)
    tiny = render(M.small_bright_light(size=12), spp=8)
    assert np.isfinite(tiny.image).all() and tiny.image[..., :3].max() > 0
    # The camera inside a glass ball: every path starts with refractions.
    ball = A.uv_sphere(1.0, rings=16, segments=32)
    glass = Material("glass", [Lobe("glass", (1, 1, 1), roughness=0.0, ior=1.5)])
    floor = A.quad((-4, -4, -1.5), (8, 0, 0), (0, 8, 0))
    data = A.scene([("ball", ball, 0), ("floor", floor, 1)], [glass, A.diffuse(0.8)],
                   A.camera((0, 0, 0), (1, 0, -0.5), size=12),
                   lights=[A.point_light((0, 0, 3), 100.0)], max_bounces=6)
    one = Renderer(copy.deepcopy(data), RenderSettings(algorithm="bdpt", spp=4, seed=9, threads=1)).run()
    two = Renderer(copy.deepcopy(data), RenderSettings(algorithm="bdpt", spp=4, seed=9, threads=1)).run()
    assert np.isfinite(one.image).all() and one.image[..., :3].max() > 0
    assert np.array_equal(one.image, two.image)


def test_stop_mid_render_finishes_cleanly(box):
    r = Renderer(copy.deepcopy(box), RenderSettings(algorithm="bdpt", time=0.3, threads=2))
    snap = r.run()
    assert np.isfinite(snap.image).all() and r.stats()["samples"] > 0


def test_a_scene_bdpt_does_not_model_warns_and_renders_with_path_tracing(box):
    """A transparent surface (its shadow rays must pass it) is outside what the light
    subpaths model: the render says so and path traces, the same image as PT's."""
    data = copy.deepcopy(box)
    data.materials[0].lobes.append(Lobe("transparent", color=(0.3, 0.3, 0.3)))
    renderer = Renderer(data, RenderSettings(algorithm="bdpt", spp=8, seed=3, threads=2, batch=1024))
    snap = renderer.run()
    assert renderer.settings.algorithm == "pt"
    assert any("bdpt:" in w and "transparent" in w and "path tracing" in w for w in data.warnings)
    reference = Renderer(copy.deepcopy(data), RenderSettings(algorithm="pt", spp=8, seed=3, threads=2,
                                                              batch=1024)).run()
    np.testing.assert_array_equal(snap.image, reference.image)
    # Negative control: the box itself (nothing BDPT lacks) stays bidirectional.
    plain = Renderer(copy.deepcopy(box), RenderSettings(algorithm="bdpt", spp=1, seed=3, threads=2, batch=1024))
    assert plain.settings.algorithm == "bdpt"


def test_light_path_settings_bdpt_does_not_follow_are_named(box):
    """Film exposure changes the image: BDPT hands such a scene to the path tracer. A
    per-type bounce limit below Max Bounces only warns (BDPT keeps Max Bounces alone); one at
    Max Bounces binds nothing and says nothing."""
    data = copy.deepcopy(box)
    data.light_paths = {"exposure": 2.0}
    r = Renderer(data, RenderSettings(algorithm="bdpt", spp=1, seed=3, threads=2, batch=1024))
    assert r.settings.algorithm == "pt" and any("exposure" in w for w in data.warnings)
    data = copy.deepcopy(box)
    data.light_paths = {"diffuse_bounces": 1, "glossy_bounces": data.max_bounces}
    r = Renderer(data, RenderSettings(algorithm="bdpt", spp=1, seed=3, threads=2, batch=1024))
    assert r.settings.algorithm == "bdpt"
    assert [w for w in data.warnings if "bounce limits" in w] == [
        "bdpt: the per-type bounce limits (diffuse_bounces 1) are not followed by bidirectional "
        "paths; Max Bounces alone limits them"]
