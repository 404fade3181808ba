"""Bad scenes over every integrator: each either fails with a SceneError naming the object,
or renders a finite image with a warning naming what it left out. A stopped render shows
the best estimate it has, and nothing prints a numpy RuntimeWarning."""
from __future__ import annotations

import copy
import math
import time
import warnings

import numpy as np
import pytest

import analytic_scenes as A
import mlt_scenes as S
from tempera import Light, Lobe, Material
from tempera.renderer import Renderer, RenderSettings
from tempera.scene_data import SceneError

ALGORITHMS = ["pt", "pssmlt", "remlt"]


def render(data, algorithm, **extra):
    """Renders with every numpy warning turned into an error: none may reach stderr."""
    settings = dict(algorithm=algorithm, spp=4, threads=1, chains=256)
    settings.update(extra)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = Renderer(data, RenderSettings(**settings))
        snap = r.run()
        stats = r.stats()
    assert np.isfinite(snap.image).all() and np.isfinite(snap.variance).all()
    assert all(math.isfinite(v) for v in (stats["spp"], stats["samples_per_second"]))
    return r, snap, stats


def floor_scene(lights=(), materials=None, world=(0, 0, 0)):
    floor = A.quad((-2, -2, 0), (4, 0, 0), (0, 4, 0))
    return A.scene([("floor", floor, 0)], materials or [A.diffuse(0.8)],
                   A.camera((0.3, -0.4, 2.0), (0, 0, 0), size=8), lights=list(lights),
                   world=world, max_bounces=2)


def area_lamp(name, size=1.0, scale=1.0, energy=100.0):
    m = np.diag([scale, scale, scale, 1.0])
    m[2, 3] = 1.0
    return Light(name=name, kind="area", to_world=m, color=(1, 1, 1), energy=energy, size=size)


LAMP_CASES = {
    "zero-scale area lamp": (lambda: [area_lamp("Squashed", scale=0.0)], "Squashed"),
    "lamp of size 1e-30": (lambda: [area_lamp("Speck", size=1e-30)], "Speck"),
    "scene scaled by 1e-30": (lambda: [area_lamp("Shrunk", scale=1e-30)], "Shrunk"),
    "negative lamp power": (lambda: [A.point_light((0, 0, 1), -100.0, name="Sink")], "Sink"),
}


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("case", list(LAMP_CASES))
def test_a_lamp_that_emits_nothing_is_named_and_the_black_image_is_explained(case, algorithm):
    lights, name = LAMP_CASES[case]
    data = floor_scene(lights())
    r, snap, stats = render(data, algorithm)
    assert any(f"'{name}'" in w for w in data.warnings), data.warnings
    assert not r.scene.has_light            # so render.py and the engine warn "no lights"
    assert snap.image[..., :3].max() == 0.0
    assert stats["rejected_paths"] == 0     # not reported as "non-finite paths"


def test_ior_zero_and_negative_emission_are_named():
    glass = Material("Odd Glass", [Lobe("glass", ior=0.0)], emission=(-1.0, 0.0, 0.0))
    data = floor_scene([A.point_light((0, 0, 1), 100.0)], [glass])
    render(data, "pt")
    text = " ".join(data.warnings)
    assert "material 'Odd Glass': IOR 0 is not physical" in text
    assert "material 'Odd Glass': negative emission" in text


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_radiance_near_float_max_stays_finite_without_numpy_warnings(algorithm):
    r, snap, stats = render(S.overflow(size=8), algorithm)
    assert snap.image[..., :3].max() > 0


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.positions.__setitem__((0, 1), np.nan), "object 'floor' has vertices that are NaN"),
    (lambda d: setattr(d, "camera", None), "no active camera"),
    (lambda d: setattr(d.camera, "width", 0), "resolution 0x8 is empty"),
    (lambda d: d.triangles.__setitem__((0, 0), 99), "indexes a vertex that does not exist"),
    (lambda d: d.material_ids.__setitem__(0, 5), "indexes a material that does not exist"),
    (lambda d: setattr(d.materials[0].lobes[0], "roughness", np.inf), "material 'diffuse' has a value"),
    (lambda d: setattr(d.lights[0], "energy", np.nan), "light 'Point' has a value"),
    (lambda d: setattr(d, "world", (np.nan, 0, 0)), "world .World.: a colour"),
])
def test_scenes_that_cannot_render_name_the_fault(mutate, message):
    data = floor_scene([A.point_light((0, 0, 1), 100.0)])
    mutate(data)
    with pytest.raises(SceneError, match=message):
        Renderer(data, RenderSettings(spp=1, threads=1))


def test_degenerate_triangles_are_dropped_with_a_warning():
    data = floor_scene([A.point_light((0, 0, 1), 100.0)])
    data.positions = data.positions.copy()
    data.positions[data.triangles[0]] = data.positions[data.triangles[0][0]]  # zero area
    r, snap, _ = render(data, "pt")
    assert any("object 'floor': dropped 2 degenerate" in w for w in data.warnings), data.warnings


def big_bootstrap(data, algorithm, **extra):
    """A render whose bootstrap alone takes seconds (2 x 2M paths)."""
    return Renderer(data, RenderSettings(algorithm=algorithm, spp=None, time=60.0, threads=2,
                                         chains=4096, bootstrap=2_000_000, **extra))


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_a_time_budget_shorter_than_the_bootstrap_shows_the_bootstrap_image(algorithm):
    """The bootstrap's uniform points are path-traced samples: a render stopped before its
    first mutation shows their estimate, unbiased, instead of black."""
    data = S.lit_plane(size=16)
    reference = Renderer(data, RenderSettings(spp=512, threads=2, seed=7)).run()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = Renderer(data, RenderSettings(algorithm=algorithm, time=0.1, threads=2, chains=4096,
                                          bootstrap=2_000_000))
        snap = r.run()
    stats = r.stats()
    assert stats["mutations"] == 0 and "bootstrap's path-traced estimate" in stats["message"]
    mean, ref = snap.image[..., :3].mean(), reference.image[..., :3].mean()
    # b's relative error is the image mean's (same samples); 5 standard errors, plus the
    # reference's own noise.
    rel_err = stats["b_bootstrap_stderr"] / stats["b_bootstrap"]
    ref_err = math.sqrt(reference.variance.sum()) / reference.variance.size / ref
    assert abs(mean / ref - 1) < 5 * math.hypot(rel_err, ref_err), (mean, ref, rel_err)


def test_a_cancel_during_the_bootstrap_keeps_its_image():
    r = big_bootstrap(S.lit_plane(size=16), "remlt")
    r.start()
    time.sleep(0.1)
    r.cancel()
    r.wait()
    snap = r.snapshot()
    assert np.isfinite(snap.image).all() and snap.image[..., :3].mean() > 0.1
    assert r.stats()["mutations"] == 0


@pytest.mark.parametrize("bad, message", [
    (dict(seed=-1), "seed must lie in"),
    (dict(seed=2**64), "seed must lie in"),
    (dict(spp=2**63), "spp must be at most"),
    (dict(time=math.inf), "time must be finite"),
    (dict(threads=10_000), "threads must be at most"),
    (dict(max_bounces=2**40), "max bounces must be at most"),
    (dict(algorithm="remlt", levels=1000), "levels must be at most"),
    (dict(algorithm="remlt", chains=100_000_000), "chains must be at most"),
    (dict(algorithm="remlt", chains=2**19, threads=1024), "the render would need"),
])
def test_settings_that_ask_for_too_much_are_refused_before_allocating(bad, message):
    settings = dict(spp=1, threads=1)
    settings.update(bad)
    if "time" in bad:
        settings["spp"] = None
    with pytest.raises(SceneError, match=message):
        Renderer(floor_scene([A.point_light((0, 0, 1), 100.0)]), RenderSettings(**settings))


def test_the_memory_check_names_the_settings_to_lower(monkeypatch):
    import tempera.renderer as renderer
    monkeypatch.setattr(renderer, "physical_memory", lambda: 2**30)  # a 1 GiB machine
    data = floor_scene([A.point_light((0, 0, 1), 100.0)])
    with pytest.raises(SceneError, match="lower the chains, threads, max bounces or spp"):
        Renderer(copy.deepcopy(data), RenderSettings(algorithm="remlt", spp=1, threads=8,
                                                     chains=2**20, max_bounces=64))
    Renderer(data, RenderSettings(algorithm="remlt", spp=1, threads=1))  # the default fits
