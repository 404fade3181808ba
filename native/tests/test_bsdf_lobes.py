"""Component tests of the BSDF lobes, as pbrt-v4 and Mitsuba 3 have them, through the
test-only binding tempera._core.BsdfProbe (one lobe set, one outgoing direction, arrays of
directions):

- chi-square: the directions sample() draws follow the pdf eval() reports, binned over the
  sphere, with one more bin for the samples that produce no smooth direction (so a pdf that
  does not integrate to the sampler's success rate fails too); a deliberately wrong pdf must
  fail the same test (negative control);
- consistency: each sample's weight is f |cos| / pdf from eval() at its direction;
- energy: a white lobe in a white furnace reflects at most what it receives, and
  Multiscatter GGX reflects all of it (white conductors, white glossy, clear glass);
- reciprocity, for the lobes where it holds.

Fixed seeds; tolerances from the Monte Carlo standard error.
"""
import math

import numpy as np
import pytest

from tempera import Lobe, Material, _core
from tempera.native_scene import material_desc

N = 100_000          # samples per test
BINS_MU, BINS_PHI = 16, 32
SUB = 12             # sub-samples per bin side for integrating the pdf
MIN_EXPECTED = 5.0
P_MIN = 1e-4         # chi-square significance (the suite runs a few dozen of them)


def probe(lobes, wo, tangent=None, layer_normal=None):
    records = material_desc(Material("m", list(lobes)))
    as_array = (lambda v: None if v is None else np.asarray(v, np.float32))
    return _core.BsdfProbe(records, as_array(wo), as_array(tangent), as_array(layer_normal))


def direction(theta_deg, phi_deg=0.0):
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return [math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)]


def draw(p, n=N, seed=1):
    u = np.random.default_rng(seed).random((n, 3), dtype=np.float32)
    return p.sample(u)


def grid_directions():
    """Bin-centre sub-sample directions on the sphere, uniform in (cos theta, phi): each
    carries the solid angle 4 pi / (number of sub-samples)."""
    m = BINS_MU * SUB
    k = BINS_PHI * SUB
    mu = -1.0 + (np.arange(m) + 0.5) * (2.0 / m)
    phi = (np.arange(k) + 0.5) * (2.0 * np.pi / k)
    mu, phi = np.meshgrid(mu, phi, indexing="ij")
    s = np.sqrt(np.maximum(0.0, 1.0 - mu * mu))
    d = np.stack([s * np.cos(phi), s * np.sin(phi), mu], -1).reshape(-1, 3).astype(np.float32)
    return d, 4.0 * np.pi / (m * k)


def bin_index(wi):
    mu = np.clip(wi[:, 2], -1.0, 1.0)
    phi = np.mod(np.arctan2(wi[:, 1], wi[:, 0]), 2.0 * np.pi)
    i = np.minimum(((mu + 1.0) * 0.5 * BINS_MU).astype(int), BINS_MU - 1)
    j = np.minimum((phi / (2.0 * np.pi) * BINS_PHI).astype(int), BINS_PHI - 1)
    return i * BINS_PHI + j


def expected_counts(pdf_of, n):
    d, d_omega = grid_directions()
    pdf = pdf_of(d).reshape(BINS_MU, SUB, BINS_PHI, SUB)
    return n * pdf.sum(axis=(1, 3)).reshape(-1) * d_omega


def chi2_p_value(observed, expected):
    """Pearson's test, bins with small expectation merged (pbrt's rule); Wilson-Hilferty."""
    order = np.argsort(expected)
    obs, exp = observed[order].astype(float), expected[order]
    merged_o, merged_e, acc_o, acc_e = [], [], 0.0, 0.0
    for o, e in zip(obs, exp):
        acc_o, acc_e = acc_o + o, acc_e + e
        if acc_e >= MIN_EXPECTED:
            merged_o.append(acc_o)
            merged_e.append(acc_e)
            acc_o = acc_e = 0.0
    if acc_e > 0.0 or acc_o > 0.0:
        if acc_o > 0.0 and acc_e == 0.0 and not merged_e:
            return 0.0
        merged_o[-1] += acc_o
        merged_e[-1] += acc_e
    o, e = np.array(merged_o), np.array(merged_e)
    stat = float(((o - e) ** 2 / e).sum())
    dof = len(o) - 1
    if dof < 1:
        return 1.0
    z = ((stat / dof) ** (1.0 / 3.0) - (1.0 - 2.0 / (9.0 * dof))) / math.sqrt(2.0 / (9.0 * dof))
    return 0.5 * math.erfc(z / math.sqrt(2.0))


def sampling_p_value(p, pdf_of=None):
    """p-value of sample() against pdf_of (default: the probe's own eval pdf)."""
    wi, _, _, ok, delta = draw(p)
    smooth = ok.astype(bool) & ~delta.astype(bool)
    observed = np.bincount(bin_index(wi[smooth]), minlength=BINS_MU * BINS_PHI)
    pdf_of = pdf_of or (lambda d: p.eval(d)[1])
    expected = expected_counts(pdf_of, N)
    # One more bin: the samples that give no smooth direction (failures and delta lobes).
    observed = np.append(observed, N - smooth.sum())
    expected = np.append(expected, max(N - expected.sum(), 0.0))
    return chi2_p_value(observed, expected)


WHITE = (1.0, 1.0, 1.0)
# Each lobe kind, rough enough for the bins to resolve it, with a grazing-ish and a steep view.
CASES = {
    "diffuse": ([Lobe("diffuse", color=(0.8, 0.6, 0.4))], 30),
    "oren_nayar": ([Lobe("diffuse", color=(0.8, 0.6, 0.4), roughness=0.8)], 60),
    "translucent": ([Lobe("translucent", color=(0.5, 0.7, 0.9))], 40),
    "glossy": ([Lobe("glossy", color=WHITE, roughness=0.5)], 50),
    "glossy_multiscatter": ([Lobe("glossy", color=(0.9, 0.5, 0.2), roughness=0.6, multiscatter=True)], 70),
    "metal": ([Lobe("metal", color=(0.9, 0.6, 0.3), tint=(0.8, 0.9, 1.0), roughness=0.45)], 35),
    "glass_outside": ([Lobe("glass", color=WHITE, roughness=0.5, ior=1.5)], 40),
    "glass_multiscatter": ([Lobe("glass", color=WHITE, roughness=0.7, ior=1.33, multiscatter=True)], 20),
    "plastic": ([Lobe("plastic", color=(0.8, 0.8, 0.8), roughness=0.5, multiscatter=True)], 45),
    "plastic_rough_diffuse": ([Lobe("plastic", color=(0.2, 0.5, 0.8), roughness=0.4, ior=1.45,
                                    specular=1.6, tint=(1.0, 0.8, 0.6), diffuse_roughness=0.7)], 65),
    "coat_over_plastic": ([Lobe("coat", color=(0.9, 0.7, 0.5), roughness=0.5, ior=1.5, weight=0.8),
                           Lobe("plastic", color=(0.8, 0.2, 0.2), roughness=0.6)], 55),
    "transparent_mix": ([Lobe("transparent", color=WHITE, weight=0.3),
                         Lobe("diffuse", color=(0.8, 0.8, 0.8), weight=0.7)], 30),
    "sheen": ([Lobe("sheen", color=(0.9, 0.7, 0.5), roughness=0.5)], 60),
    "sheen_smooth": ([Lobe("sheen", color=WHITE, roughness=0.2)], 75),
    "sheen_over_coat_over_plastic": ([Lobe("sheen", color=WHITE, roughness=0.7, weight=0.8),
                                      Lobe("coat", color=WHITE, roughness=0.3, ior=1.5, weight=0.6),
                                      Lobe("plastic", color=(0.2, 0.5, 0.8), roughness=0.5)], 40),
}
# A coat (and the sheen over it) with its own normal, tilted from the shading normal.
COAT_NORMAL = [0.35, -0.2, 0.91]
LAYERED = [Lobe("sheen", color=WHITE, roughness=0.6, weight=0.7),
           Lobe("coat", color=WHITE, roughness=0.35, ior=1.5),
           Lobe("plastic", color=(0.6, 0.4, 0.3), roughness=0.5)]
ANISOTROPIC = ([Lobe("glossy", color=WHITE, roughness=0.6, anisotropy=0.6, rotation=0.15)], 50)


@pytest.mark.parametrize("name", sorted(CASES))
def test_sampling_matches_pdf(name):
    lobes, theta = CASES[name]
    assert sampling_p_value(probe(lobes, direction(theta, 20.0))) > P_MIN


def test_anisotropic_sampling_matches_pdf():
    lobes, theta = ANISOTROPIC
    p = probe(lobes, direction(theta, 20.0), tangent=[1.0, 0.2, 0.0])
    assert sampling_p_value(p) > P_MIN


def test_wrong_pdfs_fail_the_chi_square_test():
    """Negative controls: the test has the power to reject a pdf that is a little off."""
    lambert = probe([Lobe("diffuse")], direction(30))
    assert sampling_p_value(lambert, lambda d: np.maximum(d[:, 2], 0) ** 1.1 * (2.1 / (2 * np.pi))) < 1e-6
    glossy = probe([Lobe("glossy", color=WHITE, roughness=0.5)], direction(50))
    rougher = probe([Lobe("glossy", color=WHITE, roughness=0.55)], direction(50))
    assert sampling_p_value(glossy, lambda d: rougher.eval(d)[1]) < 1e-6
    # Anisotropy turned the wrong way round.
    tangent = [1.0, 0.0, 0.0]
    aniso = probe([Lobe("glossy", color=WHITE, roughness=0.6, anisotropy=0.6)], direction(50, 20), tangent)
    turned = probe([Lobe("glossy", color=WHITE, roughness=0.6, anisotropy=-0.6)], direction(50, 20), tangent)
    assert sampling_p_value(aniso, lambda d: turned.eval(d)[1]) < 1e-6


@pytest.mark.parametrize("name", sorted(CASES))
def test_sample_weight_is_f_cos_over_pdf(name):
    lobes, theta = CASES[name]
    p = probe(lobes, direction(theta, 20.0))
    wi, weight, pdf, ok, delta = draw(p, n=20_000, seed=2)
    smooth = ok.astype(bool) & ~delta.astype(bool)
    assert smooth.sum() > 1000
    f, pdf_eval = p.eval(wi[smooth])
    np.testing.assert_allclose(pdf[smooth], pdf_eval, rtol=2e-4)
    expected = f * (np.abs(wi[smooth, 2]) / pdf_eval)[:, None]
    np.testing.assert_allclose(weight[smooth], expected, rtol=2e-4, atol=1e-6)
    assert np.isfinite(weight[ok.astype(bool)]).all()


def furnace(lobes, theta, tangent=None, n=N, seed=3):
    """Mean and standard error of the sample weight: the lobe's albedo seen from theta."""
    _, weight, _, ok, _ = draw(probe(lobes, direction(theta, 10.0), tangent), n=n, seed=seed)
    w = weight.mean(axis=1) * ok
    return w.mean(), w.std() / math.sqrt(n)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("theta", [5, 45, 80])
def test_white_furnace_energy_is_bounded(name, theta):
    lobes, _ = CASES[name]
    white = [Lobe(lobe.kind, color=WHITE if lobe.kind != "coat" else lobe.color,
                  roughness=lobe.roughness, ior=lobe.ior, tint=WHITE if lobe.kind == "metal" else lobe.tint,
                  specular=lobe.specular, weight=lobe.weight, multiscatter=lobe.multiscatter,
                  diffuse_roughness=lobe.diffuse_roughness) for lobe in lobes]
    mean, se = furnace(white, theta)
    assert mean <= 1.0 + 4 * se + 2e-3, (name, theta, mean, se)


@pytest.mark.parametrize("roughness", [0.2, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("theta", [0, 40, 75, 88])
@pytest.mark.parametrize("kind", ["glossy", "metal"])
def test_multiscatter_white_conductor_conserves_energy(kind, roughness, theta):
    lobes = [Lobe(kind, color=WHITE, roughness=roughness, multiscatter=True)]
    mean, se = furnace(lobes, theta)
    # The tables' linear interpolation is good to a few 1e-3 (Cycles' is the same).
    assert abs(mean - 1.0) < 4 * se + 5e-3, (mean, se)
    single, se1 = furnace([Lobe(kind, color=WHITE, roughness=roughness)], theta)
    if roughness >= 0.5:
        assert single < mean - 10 * se1  # and single scattering does lose energy


@pytest.mark.parametrize("roughness", [0.3, 0.7])
@pytest.mark.parametrize("theta", [10, 60])
@pytest.mark.parametrize("inside", [False, True])
def test_multiscatter_clear_glass_conserves_energy(roughness, theta, inside):
    lobes = [Lobe("glass", color=WHITE, roughness=roughness, ior=1.5, multiscatter=True)]
    wo = direction(theta, 10.0)
    if inside:  # seen from inside: the geometric normal faces away from wo
        wo = [-c for c in wo]
    _, weight, _, ok, _ = draw(probe(lobes, wo), n=N, seed=4)
    w = weight.mean(axis=1) * ok
    assert abs(w.mean() - 1.0) < 4 * w.std() / math.sqrt(N) + 5e-3, w.mean()


def test_multiscatter_anisotropic_conductor():
    # Cycles compensates anisotropic GGX with the isotropic tables read at the geometric-mean
    # roughness sqrt(alpha_x alpha_y): close to 1 for mild anisotropy, short of it for strong
    # anisotropy (measured at 50 degrees: 0.87-0.93 for anisotropy 0.5), never above.
    for roughness in (0.4, 0.7):
        mild, se = furnace([Lobe("metal", color=WHITE, roughness=roughness, anisotropy=0.1,
                                 multiscatter=True)], 50, tangent=[0.0, 1.0, 0.0])
        assert abs(mild - 1.0) < 4 * se + 1.5e-2, (roughness, mild)
        strong, se = furnace([Lobe("metal", color=WHITE, roughness=roughness, anisotropy=0.5,
                                   multiscatter=True)], 50, tangent=[0.0, 1.0, 0.0])
        assert 0.8 < strong < 1.0 + 4 * se, (roughness, strong)


def test_oren_nayar_white_is_energy_preserving():
    # Cycles' Oren-Nayar adds the OpenPBR multiple-scattering term: a white surface at any
    # roughness reflects (almost) everything; the fitted average leaves about 1%.
    for sigma in (0.3, 1.0):
        for theta in (0, 60):
            mean, se = furnace([Lobe("diffuse", color=WHITE, roughness=sigma)], theta)
            assert abs(mean - 1.0) < 4 * se + 1.5e-2, (sigma, theta, mean)


def test_transparent_passes_straight_through():
    wo = direction(35, 70)
    p = probe([Lobe("transparent", color=(0.2, 0.4, 0.6))], wo)
    wi, weight, pdf, ok, delta = draw(p, n=10)
    assert ok.all() and delta.all()
    np.testing.assert_allclose(wi, -np.tile(wo, (10, 1)), atol=1e-6)
    np.testing.assert_allclose(weight, np.tile([0.2, 0.4, 0.6], (10, 1)), rtol=1e-6)
    f, pdf_eval = p.eval(wi)
    assert (f == 0).all() and (pdf_eval == 0).all()  # a delta lobe has no density


def reciprocal_pairs(seed=5, n=2000):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2 * n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 2] = np.abs(v[:, 2])
    return v[:n].astype(np.float32), v[n:].astype(np.float32)


@pytest.mark.parametrize("lobes", [
    [Lobe("diffuse", color=(0.8, 0.6, 0.4))],
    [Lobe("diffuse", color=(0.8, 0.6, 0.4), roughness=0.7)],
    [Lobe("glossy", color=(0.9, 0.8, 0.7), roughness=0.4)],
    [Lobe("metal", color=(0.9, 0.6, 0.3), tint=(0.7, 0.8, 0.9), roughness=0.5)],
    [Lobe("glass", color=WHITE, roughness=0.5, ior=1.5)],   # its reflection
], ids=["lambert", "oren_nayar", "glossy", "metal", "glass_reflection"])
def test_reciprocity(lobes):
    a, b = reciprocal_pairs()
    fab = np.array([probe(lobes, a[i]).eval(b[i:i + 1])[0][0] for i in range(200)])
    fba = np.array([probe(lobes, b[i]).eval(a[i:i + 1])[0][0] for i in range(200)])
    np.testing.assert_allclose(fab, fba, rtol=1e-4, atol=1e-6)


def test_anisotropic_reciprocity():
    a, b = reciprocal_pairs()
    lobes = [Lobe("glossy", color=WHITE, roughness=0.5, anisotropy=-0.5, rotation=0.1)]
    t = [0.3, 1.0, 0.0]
    fab = np.array([probe(lobes, a[i], t).eval(b[i:i + 1])[0][0] for i in range(200)])
    fba = np.array([probe(lobes, b[i], t).eval(a[i:i + 1])[0][0] for i in range(200)])
    np.testing.assert_allclose(fab, fba, rtol=1e-4, atol=1e-6)


def test_tables_agree_with_monte_carlo_albedo():
    """The energy tables hold the single-scattering albedo the lobes themselves have."""
    for rough, theta in [(0.3, 20), (0.6, 60), (0.9, 85)]:
        mean, se = furnace([Lobe("glossy", color=WHITE, roughness=rough)], theta)
        table = _core.albedo_lookup("ggx_E", rough, math.cos(math.radians(theta)))
        assert abs(mean - table) < 4 * se + 3e-3, (rough, theta, mean, table)


@pytest.mark.parametrize("kind", ["glossy", "glass", "metal", "plastic", "diffuse"])
def test_colours_above_one_stay_finite_and_positive(kind):
    # At roughness 1 the multiple-scattering series of a colour of 3 would diverge.
    lobes = [Lobe(kind, color=(3.0, 1.0, 0.0), roughness=1.0, multiscatter=True)]
    _, weight, _, ok, _ = draw(probe(lobes, direction(60)), n=5000, seed=6)
    assert ok.any() and np.isfinite(weight).all() and (weight >= 0).all()


def test_own_normal_layers_sample_their_pdf():
    """Coat and sheen in frames of their own (Coat Normal): sampling follows eval's pdf, each
    weight is f |cos| / pdf, and a white furnace stays bounded."""
    p = probe(LAYERED, direction(50, 20.0), layer_normal=COAT_NORMAL)
    assert sampling_p_value(p) > P_MIN
    wi, weight, pdf, ok, delta = draw(p, n=20_000, seed=2)
    smooth = ok.astype(bool) & ~delta.astype(bool)
    f, pdf_eval = p.eval(wi[smooth])
    np.testing.assert_allclose(pdf[smooth], pdf_eval, rtol=2e-4)
    np.testing.assert_allclose(weight[smooth], f * (np.abs(wi[smooth, 2]) / pdf_eval)[:, None],
                               rtol=2e-4, atol=1e-6)
    white = [Lobe("sheen", color=WHITE, roughness=0.6), Lobe("coat", color=WHITE, roughness=0.35),
             Lobe("diffuse", color=WHITE)]
    _, weight, _, ok, _ = draw(probe(white, direction(50, 20.0), layer_normal=COAT_NORMAL))
    w = weight.mean(axis=1) * ok
    assert w.mean() <= 1.0 + 4 * w.std() / math.sqrt(N) + 2e-3


def test_own_normal_turns_the_coat():
    """Negative control: the tilted coat's highlight moves, so the shading normal's pdf no
    longer describes its samples."""
    coat = [Lobe("coat", color=WHITE, roughness=0.3, ior=1.5)]
    tilted = probe(coat, direction(40, 20.0), layer_normal=COAT_NORMAL)
    flat = probe(coat, direction(40, 20.0))
    assert sampling_p_value(tilted, lambda d: flat.eval(d)[1]) < 1e-6


def test_sheen_is_a_layer_over_its_own_node_only():
    """The sheen layer lowers the lobes of its BSDF node by what it reflects, 1 - max(albedo),
    and leaves another node's lobes (a Mix or Add beside it) as they are."""
    wo = direction(70, 10.0)
    d = np.asarray([direction(30, 200.0)], np.float32)
    diffuse = probe([Lobe("diffuse", color=WHITE)], wo).eval(d)[0][0, 0]
    sheen = [Lobe("sheen", color=WHITE, roughness=0.8, group=1)]
    alone = probe(sheen, wo)
    _, weight, _, ok, _ = draw(alone, n=2000)
    albedo = weight[ok.astype(bool), 0].mean()       # every weight is the albedo
    assert 0.2 < albedo < 0.7
    sheen_f = alone.eval(d)[0][0, 0]
    layered = probe(sheen + [Lobe("diffuse", color=WHITE, group=1)], wo).eval(d)[0][0, 0]
    beside = probe(sheen + [Lobe("diffuse", color=WHITE, group=2)], wo).eval(d)[0][0, 0]
    np.testing.assert_allclose(layered, sheen_f + (1 - albedo) * diffuse, rtol=1e-5)
    np.testing.assert_allclose(beside, sheen_f + diffuse, rtol=1e-5)
