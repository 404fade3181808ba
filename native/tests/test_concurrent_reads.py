"""Reading a render while it runs: snapshot(), image(), stats(), level_images() and
progress() from another thread, as the engine's refreshes and render.py's progress bar do.

A read must see one state the render passes through (the films and the counts that
normalise them from the same moment), and it must not change the render's own result.
"""
from __future__ import annotations

import threading

import numpy as np
import pytest

import mlt_scenes as S
from tempera.renderer import Renderer, RenderSettings

CHAINS = 256
BOOTSTRAP = 10 * CHAINS  # fixed, so that a render's bootstrap does not depend on its spp


@pytest.fixture(scope="module")
def plane():
    return S.lit_plane(size=16)


def settings(algorithm, spp, **extra):
    # No pilot: its length follows the sample budget, so renders with different budgets
    # would not trace the same chains. No automatic split: it changes the paths per
    # generation, which spp_for_generations counts as the chains.
    return RenderSettings(algorithm=algorithm, spp=spp, threads=1, seed=5, chains=CHAINS,
                          bootstrap=BOOTSTRAP, adapt_rounds=0, auto_split=False, **extra)


def spp_for_generations(plane, g):
    """The spp whose budget ends a one-worker render after exactly g generations."""
    pixels = plane.camera.width * plane.camera.height
    spp = (g * CHAINS + BOOTSTRAP) // pixels
    assert spp * pixels == g * CHAINS + BOOTSTRAP  # 16 x 16 pixels, 256 chains: exact
    return spp


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_a_snapshot_taken_while_rendering_is_a_state_the_render_passes_through(algorithm, plane):
    """Snapshots polled as fast as possible during a one-worker render; each one's image
    must equal, bit for bit, the final image of a render stopped by its budget after the
    same number of generations (which traces exactly the same chains).

    Before the worker's state was read under its lock, a snapshot read the statistics,
    the film, the film's derivative in b and the step count at different moments while the
    worker kept splatting: an image normalised by more steps than its film held, darker by
    a smooth, position-dependent factor (the film is read pixel by pixel as it grows)."""
    r = Renderer(plane, settings(algorithm, spp_for_generations(plane, 400)))
    chains = r.workers[0].stats()["chains"]
    taken = {}
    r.start()
    while not r.wait(0):
        snap = r.snapshot()
        if snap.samples and snap.samples not in taken and len(taken) < 40:
            taken[snap.samples] = snap.image
    final = r.snapshot().image
    assert len(taken) >= 5, f"only {len(taken)} snapshots during the render"
    wrong = []
    for samples, image in sorted(taken.items()):
        g, rest = divmod(samples, chains)
        reference = Renderer(plane, settings(algorithm, spp_for_generations(plane, g))).run().image
        if rest or not np.array_equal(image, reference):  # rest: counted inside a generation
            wrong.append((samples / chains, float(image[..., :3].mean() / reference[..., :3].mean())))
    assert not wrong, f"{len(wrong)} of {len(taken)} snapshots (generation, brightness ratio): {wrong[:8]}"
    assert np.array_equal(final, Renderer(plane, settings(algorithm, spp_for_generations(plane, 400))).run().image)


def poll_until_done(renderer, reads):
    """Every read the engine and render.py make, in a loop on another thread."""
    stop = threading.Event()
    errors = []

    def poll():
        try:
            while not stop.is_set():
                renderer.snapshot()
                renderer.image()
                renderer.stats()
                renderer.progress()
                renderer.level_images()
                reads[0] += 1
        except BaseException as e:  # noqa: BLE001
            errors.append(e)

    t = threading.Thread(target=poll)
    renderer.start()
    t.start()
    renderer.wait()
    stop.set()
    t.join()
    if errors:
        raise errors[0]


@pytest.mark.parametrize("algorithm", ["pt", "pssmlt", "remlt"])
def test_reads_during_the_render_do_not_change_its_result(algorithm):
    """Many short renders on two workers, polled from a third thread throughout; each final
    snapshot, level images and statistics are bit-identical to an unpolled render's."""
    data = S.cornell_box(size=24, max_bounces=4)

    def make():
        return Renderer(data, RenderSettings(algorithm=algorithm, spp=24, threads=2, seed=3,
                                             chains=CHAINS, level_images=algorithm != "pt"))

    quiet = make()
    reference = quiet.run()
    reference_stats = quiet.stats()
    reference_levels = quiet.level_images()
    reads = [0]
    for _ in range(6):
        r = make()
        poll_until_done(r, reads)
        snap = r.snapshot()
        assert np.array_equal(snap.image, reference.image)
        assert np.array_equal(snap.variance, reference.variance)
        assert snap.samples == reference.samples
        stats = r.stats()
        for key in ("samples", "rays", "b", "mutations", "acceptance", "swap_acceptance"):
            assert stats.get(key) == reference_stats.get(key), key
        if reference_levels is not None:
            assert np.array_equal(r.level_images(), reference_levels)
    assert reads[0] >= 6
