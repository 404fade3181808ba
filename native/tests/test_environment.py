"""The environment map (native/src/environment.*): its lookup conventions, its sampling
distribution, and next-event estimation with MIS in the path tracer and Metropolis,
against an answer computed independently by quadrature."""
import math

import numpy as np
import pytest

import analytic_scenes as A
from tempera import World, _core
from tempera.native_scene import world_record
from tempera.renderer import Renderer, RenderSettings

K_SIGMA = 4.5


def sky_map(width=64, height=32, seed=5):
    """A map with a bright small 'sun', a gradient and noise: hard to sample uniformly."""
    rng = np.random.default_rng(seed)
    img = np.ones((height, width, 4), np.float32)
    rows = (np.arange(height) + 0.5) / height           # row 0 at the bottom: v
    img[..., :3] = (0.2 + 0.8 * rows)[:, None, None] * (0.5 + rng.random((height, width, 3)))
    img[int(0.75 * height), int(0.6 * width), :3] = (400.0, 300.0, 200.0)
    return img


def environment(img, **fields):
    world = World(texture=_core.ImageTexture(img), **fields)
    return _core.EnvironmentMap(world_record(world), world.texture)


def directions(n, seed=1):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_equirectangular_lookup_follows_cycles():
    """Cycles: u = 0.5 - atan2(y, x) / 2pi, v = 1 - acos(z) / pi (row 0 at the bottom),
    texel centres at (i + 1/2) / size."""
    img = np.zeros((4, 8, 4), np.float32)
    img[3, 4, :3] = 1.0                   # u in [0.5, 0.625), v in [0.75, 1): up, towards -y
    env = environment(img, interpolation="Closest")
    phi = -2 * math.pi * (0.5625 - 0.5)   # the texel's centre
    theta = math.pi * (1 - 0.875)
    d = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))
    assert env.radiance(d) == pytest.approx((1, 1, 1))
    assert env.radiance((d[0], -d[1], d[2])) == pytest.approx((0, 0, 0))
    # Strength scales; an affine mapping (a Mapping node) turns the map.
    turn = np.array([[-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0]], np.float64)  # 180 deg about z
    env = environment(img, interpolation="Closest", strength=(2, 2, 2), to_texture=turn)
    assert env.radiance((-d[0], -d[1], d[2])) == pytest.approx((2, 2, 2))


def test_mirror_ball_lookup_follows_cycles():
    img = np.zeros((8, 8, 4), np.float32)
    img[4, 4, :3] = 1.0                   # the ball's centre reflects the direction -y
    env = environment(img, projection="MIRRORBALL", interpolation="Closest")
    assert env.radiance((0, -1, 0)) == pytest.approx((1, 1, 1))
    assert env.radiance((1, 0, 0)) == pytest.approx((0, 0, 0))   # u = 0.85: another texel


def test_sampling_density_is_normalised_and_matches_its_samples():
    env = environment(sky_map())
    d = directions(200000)
    pdfs = np.array([env.pdf(tuple(x)) for x in d])
    assert abs(pdfs.mean() * 4 * math.pi - 1) < 0.02        # the density integrates to 1
    rng = np.random.default_rng(3)
    for u1, u2 in rng.random((500, 2)):
        wi, le, pdf = env.sample(u1, u2)
        assert np.linalg.norm(wi) == pytest.approx(1, abs=1e-5)
        assert env.pdf(wi) == pytest.approx(pdf, rel=1e-3)
        assert env.radiance(wi) == pytest.approx(le)
    # Samples land in a cell as often as the density says: the sun's texel (1/2048 of an
    # unrotated map, whose cells are its texels) gets its share, binomially.
    h, w = 32, 64
    row, col = int(0.75 * h), int(0.6 * w)
    phi, theta = -2 * math.pi * ((col + 0.5) / w - 0.5), math.pi * (1 - (row + 0.5) / h)
    centre = (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta))
    share = env.pdf(centre) * math.sin(theta) * (2 * math.pi ** 2) / (w * h)
    n = 4000
    hits = 0
    for u1, u2 in rng.random((n, 2)):
        x, y, z = env.sample(u1, u2)[0]
        hits += (int((1 - math.acos(z) / math.pi) * h),
                 int((0.5 - math.atan2(y, x) / (2 * math.pi)) * w)) == (row, col)
    assert share > 0.05
    assert abs(hits / n - share) < K_SIGMA * math.sqrt(share * (1 - share) / n)


def floor_scene(world, albedo=0.5):
    """A huge diffuse floor seen straight down by an orthographic camera: every pixel is
    albedo / pi x the irradiance the upper hemisphere of the world gives."""
    cam = A.camera((0, 0, 1), (0, 0, 0), size=8, up=(0, 1, 0))
    cam.projection, cam.half_width, cam.half_height = "ORTHOGRAPHIC", 0.5, 0.5
    floor = A.quad((-1e3, -1e3, 0), (2e3, 0, 0), (0, 2e3, 0))
    return A.scene([("Floor", floor, 0)], [A.diffuse(albedo)], cam, world=world, max_bounces=0)


def irradiance_by_quadrature(env, n_theta, n_phi):
    """E = integral of L cos over the upper hemisphere, by the midpoint rule."""
    theta = (np.arange(n_theta) + 0.5) / n_theta * (math.pi / 2)
    phi = (np.arange(n_phi) + 0.5) / n_phi * (2 * math.pi)
    total = np.zeros(3)
    for t in theta:
        w = math.cos(t) * math.sin(t) * (math.pi / 2 / n_theta) * (2 * math.pi / n_phi)
        st, ct = math.sin(t), math.cos(t)
        for p in phi:
            total += np.array(env.radiance((st * math.cos(p), st * math.sin(p), ct))) * w
    return total


@pytest.fixture(scope="module")
def sun_world():
    """A rotated, scaled map with a texel 4000x brighter than the sky (a small sun), and
    the floor's expected radiance with the quadrature's own error (n against 2n)."""
    img = np.ones((16, 32, 4), np.float32)
    img[..., :3] = sky_map(32, 16)[..., :3]
    img[12, 20, :3] = (4000.0, 3000.0, 2000.0)
    c, s = math.cos(0.5), math.sin(0.5)       # the Mapping node's rotation: tilt the sun
    rot = np.array([[0.8, -0.6, 0, 0], [0.6 * c, 0.8 * c, -s, 0], [0.6 * s, 0.8 * s, c, 0]])
    world = World(texture=_core.ImageTexture(img), strength=(0.5, 0.5, 0.5), to_texture=rot)
    env = _core.EnvironmentMap(world_record(world), world.texture)
    fine, coarse = irradiance_by_quadrature(env, 200, 400), irradiance_by_quadrature(env, 100, 200)
    return world, 0.5 / math.pi * fine, 0.5 / math.pi * np.abs(fine - coarse)


def test_path_tracer_under_an_environment_map(sun_world):
    world, expected, quad_error = sun_world
    snap = Renderer(floor_scene(world), RenderSettings(spp=256, seed=2)).run()
    img, var = snap.image[..., :3].reshape(-1, 3), snap.variance.reshape(-1, 3)
    mean, se = img.mean(axis=0), np.sqrt(var.sum(axis=0)) / len(img)
    print(mean, expected, se, quad_error)
    assert np.all(se < 0.01 * expected)          # importance sampling keeps the noise low
    assert np.all(np.abs(mean - expected) < K_SIGMA * se + quad_error)
    # Negative control: the same map unrotated lights the floor measurably differently.
    plain = World(texture=world.texture, strength=world.strength)
    other = Renderer(floor_scene(plain), RenderSettings(spp=256, seed=2)).run().image[..., :3]
    assert np.all(np.abs(other.reshape(-1, 3).mean(axis=0) - expected) > K_SIGMA * se + quad_error)


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_metropolis_under_an_environment_map(sun_world, algorithm):
    """Metropolis shares the path evaluator and its next-event estimation: same answer.
    Its pixels are correlated, so the noise comes from the spread of four seeds."""
    world, expected, quad_error = sun_world
    means = np.array([Renderer(floor_scene(world), RenderSettings(algorithm=algorithm, spp=64, seed=s))
                      .run().image[..., :3].reshape(-1, 3).mean(axis=0) for s in range(4)])
    se = means.std(axis=0, ddof=1) / 2
    print(algorithm, means.mean(axis=0), expected, se)
    assert np.all(np.abs(means.mean(axis=0) - expected) < K_SIGMA * se + quad_error + 0.002 * expected)


def sun_disc_world(elevation=0.6, half_angle=0.01, single=False):
    """A dim constant sky and Cycles' sun disc model, turned by a Mapping-like rotation
    (the disc is evaluated in the texture space, sampled around its world direction)."""
    c, s = math.cos(0.4), math.sin(0.4)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])          # texture = rot @ world
    sun_tex = np.array([0.0, math.cos(elevation), math.sin(elevation)])
    disc = _core.SunDisc()
    disc.half_angle, disc.elevation, disc.above_horizon_only = half_angle, elevation, single
    disc.direction, disc.world_direction = sun_tex, rot.T @ sun_tex
    disc.bottom, disc.top = (3000.0, 2000.0, 1000.0), (5000.0, 4000.0, 3000.0)
    disc.to_texture = np.hstack([rot, np.zeros((3, 1))]).reshape(12)
    img = np.full((8, 16, 4), 0.1, np.float32)
    return World(texture=_core.ImageTexture(img), sun=disc), rot.T @ sun_tex


def around(axis, angle, phi):
    frame_u = np.cross(axis, (1.0, 0, 0) if abs(axis[0]) < 0.9 else (0, 1.0, 0))
    frame_u /= np.linalg.norm(frame_u)
    frame_v = np.cross(axis, frame_u)
    return math.cos(angle) * axis + math.sin(angle) * (math.cos(phi) * frame_u + math.sin(phi) * frame_v)


def test_sun_disc_follows_cycles_model_and_its_sampling_is_consistent():
    world, sun = sun_disc_world()
    env = _core.EnvironmentMap(world_record(world), world.texture)
    h = 0.01
    # The centre is halfway between bottom and top; the rim is limb-darkened to 0.4.
    assert np.array(env.radiance(tuple(sun))) - 0.1 == pytest.approx((4000, 3000, 2000), rel=1e-3)
    c, s = math.cos(0.4), math.sin(0.4)
    for r, phi in ((0.99, 0.3), (0.5, 2.0), (0.9, 4.0)):
        d = around(sun, r * h, phi)
        co = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ d
        y = (math.asin(co[2]) - 0.6) / (2 * h) + 0.5
        colour = np.array((3000.0, 2000.0, 1000.0)) * (1 - y) + np.array((5000.0, 4000.0, 3000.0)) * y
        limb = 1 - 0.6 * (1 - math.sqrt(1 - r * r))
        assert np.array(env.radiance(tuple(d))) - 0.1 == pytest.approx(colour * limb, rel=2e-3)
    assert env.radiance(tuple(around(sun, 1.001 * h, 0.3))) == pytest.approx((0.1, 0.1, 0.1))
    # Samples carry their own pdf; the disc's cone gets its share of them by power, and the
    # luminance over the sphere estimated from samples equals the integral the core reports.
    rng = np.random.default_rng(4)
    estimates, in_disc = [], 0
    for u1, u2 in rng.random((4000, 2)):
        wi, le, pdf = env.sample(u1, u2)
        assert env.pdf(wi) == pytest.approx(pdf, rel=1e-3)
        estimates.append((0.2126 * le[0] + 0.7152 * le[1] + 0.0722 * le[2]) / pdf)
        in_disc += 2 * math.atan2(np.linalg.norm(np.array(wi) - sun), np.linalg.norm(np.array(wi) + sun)) < h
    estimates = np.array(estimates)
    se = estimates.std() / math.sqrt(len(estimates))
    assert abs(estimates.mean() - env.luminance_integral) < K_SIGMA * se
    assert se < 0.01 * env.luminance_integral            # sampled close to proportionally
    # The cone's share: the disc's power (mean limb darkening 0.8) over the whole sky's.
    disc_power = 0.8 * (0.2126 * 4000 + 0.7152 * 3000 + 0.0722 * 2000) * 2 * math.pi * (1 - math.cos(h))
    share = disc_power / (disc_power + 0.1 * 4 * math.pi)
    assert abs(in_disc / 4000 - share) < K_SIGMA * math.sqrt(share * (1 - share) / 4000)
    # Negative control: without its cone the same disc is a needle for the map's cells.
    assert env.pdf(tuple(sun)) > 1e3


def disc_irradiance(env, sun, h, n=400):
    """The floor's irradiance from the disc by the midpoint rule in polar coordinates about
    the sun, plus the constant sky's pi x 0.1."""
    total = np.zeros(3)
    for i in range(n):
        a = (i + 0.5) / n * h
        for j in range(64):
            d = around(sun, a, 2 * math.pi * (j + 0.5) / 64)
            total += (np.array(env.radiance(tuple(d))) - 0.1) * d[2] * math.sin(a) * (h / n) * (2 * math.pi / 64)
    return total + math.pi * 0.1


@pytest.mark.parametrize("algorithm", ["pt", "remlt"])
def test_floor_under_a_sun_disc(algorithm):
    """A 0.57-degree disc dominating the sky lights a floor as the quadrature says, with the
    path tracer and with Metropolis (whose noise comes from four seeds)."""
    world, sun = sun_disc_world()
    env = _core.EnvironmentMap(world_record(world), world.texture)
    expected = 0.5 / math.pi * disc_irradiance(env, sun, 0.01)
    if algorithm == "pt":
        snap = Renderer(floor_scene(world), RenderSettings(spp=64, seed=2)).run()
        img, var = snap.image[..., :3].reshape(-1, 3), snap.variance.reshape(-1, 3)
        mean, se = img.mean(axis=0), np.sqrt(var.sum(axis=0)) / len(img)
    else:
        means = np.array([Renderer(floor_scene(world), RenderSettings(algorithm=algorithm, spp=32, seed=s))
                          .run().image[..., :3].reshape(-1, 3).mean(axis=0) for s in range(4)])
        mean, se = means.mean(axis=0), means.std(axis=0, ddof=1) / 2
    print(algorithm, mean, expected, se)
    assert np.all(se < 0.01 * expected)
    assert np.all(np.abs(mean - expected) < K_SIGMA * se + 0.002 * expected)
