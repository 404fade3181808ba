"""One frame on a Dask LocalCluster (tempera.cluster): the merge is the one-process render.

A cluster of 2 single-threaded workers renders workers 0 and 1 of a 2-worker render, so
its merged estimate must be the one a Renderer with 2 threads gives, to rounding: for PT
the film sums, for PSSMLT and REMLT the films corrected to b pooled over both workers'
bootstrap and large-step samples. One cluster serves every test (it takes seconds to
start); the test that kills a worker runs last and waits for the nanny's replacement.
"""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import mlt_scenes as S
from tempera import mlt
from tempera.cluster import ClusterError, ClusterRender, connect, render_frames
from tempera.cluster_state import merge, state_of
from tempera.renderer import Renderer, RenderSettings

pytest.importorskip("distributed")

CHAINS = 256


@pytest.fixture(scope="module")
def client():
    c = connect(workers=2, threads_per_worker=1)
    yield c
    cluster = c.cluster
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def box():
    return S.cornell_box(size=24, max_bounces=4)


def settings(algorithm, **extra):
    base = dict(algorithm=algorithm, seed=3, chains=CHAINS, bootstrap=10 * CHAINS,
                adapt_rounds=0)
    base.setdefault("spp", 16)
    base.update(extra)
    return RenderSettings(**base)


def one_process(data, s, threads=2):
    r = Renderer(data, RenderSettings(**{**s.__dict__, "threads": threads}))
    snap = r.run()
    return snap, r.stats(), r


def on_cluster(client, data, s):
    render = ClusterRender(data, s, client)
    snap = render.run()
    return snap, render.stats(), render


def started(render):
    """render started, once its first samples are in."""
    render.start()
    while render.stats()["samples"] == 0:
        assert not render.wait(0.2)
    return render


def test_pt_merge_is_the_one_process_render(client, box):
    s = settings("pt", spp=16)
    local, local_stats, _ = one_process(box, s)
    merged, stats, render = on_cluster(client, box, s)
    assert stats["cluster_shares"] == 2 and stats["threads"] == 2
    assert stats["samples"] == local_stats["samples"]
    np.testing.assert_array_equal(merged.image, local.image)
    np.testing.assert_array_equal(merged.variance, local.variance)
    # Negative control: one share's sums alone are not that render.
    alone = Renderer(box, RenderSettings(**{**s.__dict__, "threads": 1}), first_worker=0,
                     total_workers=2)
    alone.run()
    assert not np.allclose(alone.snapshot().image, local.image, rtol=1e-3)
    assert render.bytes_per_state > 0


def test_pt_merge_agrees_with_an_independent_render_within_its_variance(client, box):
    """The merged variance channel follows the merge: per-pixel z-scores against an
    independent one-process render (another seed) have mean square 1 (one-pixel filter:
    pixels independent, the variance unbiased per pixel)."""
    s = settings("pt", spp=32, pixel_filter="importance")
    merged, _, _ = on_cluster(client, box, s)
    other, _, _ = one_process(box, RenderSettings(**{**s.__dict__, "seed": 99}), threads=2)
    var = merged.variance.astype(np.float64) + other.variance
    diff = merged.image[..., :3].astype(np.float64) - other.image[..., :3]
    ok = var > 0
    z2 = diff[ok] ** 2 / var[ok]
    # 24 x 24 x 3 values: the mean of z^2 has a standard error of about sqrt(2 / n) (more
    # with 32-sample variances' own noise); a merge that double-counted or dropped a share
    # moves it by a factor of about 2.
    assert ok.sum() > 1000
    assert 0.75 < z2.mean() < 1.3, z2.mean()


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
def test_metropolis_merge_is_the_one_process_render(client, box, algorithm):
    s = settings(algorithm, spp=24)
    local, local_stats, local_renderer = one_process(box, s)
    merged, stats, render = on_cluster(client, box, s)
    np.testing.assert_allclose(merged.image, local.image, rtol=1e-6, atol=1e-7)
    assert merged.samples == local.samples
    # b pooled over every share's bootstrap and large-step samples is the b of all of them
    # at once, and not either worker's own.
    per = [w.stats() for w in local_renderer.workers]
    all_at_once = sum(p["b_sum"] for p in per) / sum(p["b_samples"] for p in per)
    assert stats["b"] == pytest.approx(all_at_once, rel=1e-12)
    assert stats["b"] == pytest.approx(local_stats["b"], rel=1e-12)
    assert stats["b_samples"] == local_stats["b_samples"]
    assert stats["b_stderr"] == pytest.approx(local_stats["b_stderr"], rel=1e-9)
    own = [p["b"] for p in per]
    assert all(abs(b - stats["b"]) > 1e-9 * stats["b"] for b in own)
    # Negative control: without the correction to the pooled b the merge is another image.
    raw = mlt.combined_image(local_renderer._frozen(films=True), box.camera.width,
                             box.camera.height, refine_b=False)[0]
    assert np.abs(raw - local.image[..., :3]).max() > 1e-4 * local.image[..., :3].max()


def test_merge_of_states_is_associative_and_keeps_the_parts(box):
    """merge() of parts in any grouping gives one state, and leaves the parts as they were."""
    s = settings("pt", spp=4)
    parts = []
    for w in range(3):
        r = Renderer(box, RenderSettings(**{**s.__dict__, "threads": 1}), first_worker=w,
                     total_workers=3)
        r.run()
        parts.append(state_of(r))
    before = parts[0].sums[0].copy()
    a = merge(parts).snapshot().image
    b = merge([merge(parts[:2]), parts[2]]).snapshot().image
    np.testing.assert_allclose(a, b, rtol=1e-6)
    np.testing.assert_array_equal(parts[0].sums[0], before)
    state = pickle.loads(pickle.dumps(parts[0]))
    np.testing.assert_array_equal(state.snapshot().image, parts[0].snapshot().image)


def test_preview_then_cancel_keeps_the_partial_merge(client, box):
    render = started(ClusterRender(box, settings("pssmlt", spp=None, time=60.0), client))
    try:
        preview = render.snapshot()
        assert np.isfinite(preview.image).all() and preview.image[..., :3].max() > 0
        render.cancel()
        assert render.wait(30.0)  # a hang check, not a timing
    finally:
        render.close()
    final = render.snapshot()
    stats = render.stats()
    assert stats["cancelled"] and stats["elapsed"] < 60.0
    assert np.isfinite(final.image).all() and final.image[..., :3].mean() > 0
    assert final.samples >= preview.samples


def test_frames_spread_over_the_cluster(client, box):
    frames = [(f, box, settings("pt", spp=2, seed=f)) for f in (1, 2, 3)]
    got = {}
    failures = render_frames(client, frames, lambda f, state: got.update({f: state}))
    assert not failures and sorted(got) == [1, 2, 3]
    for f, state in got.items():
        local, _, _ = one_process(box, settings("pt", spp=2, seed=f), threads=state.stats()["threads"])
        np.testing.assert_array_equal(state.snapshot().image, local.image)


def test_unreachable_scheduler_is_a_clear_error_within_seconds():
    t0 = time.perf_counter()
    with pytest.raises(ClusterError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        connect("tcp://127.0.0.1:9", timeout=2.0)
    assert time.perf_counter() - t0 < 20.0  # a hang check: it gives up, it does not wait on


def test_a_share_runs_where_bpy_cannot_be_imported(box, tmp_path):
    """The worker's side imports neither bpy nor the add-on: a process where `import bpy`
    fails renders a pickled scene through the task function."""
    scene = tmp_path / "scene.pkl"
    scene.write_bytes(pickle.dumps((box, settings("remlt", spp=4, threads=1))))
    code = textwrap.dedent(f"""
        import pickle, sys, time
        sys.modules["bpy"] = None  # import bpy raises ImportError
        import numpy as np
        from tempera.cluster_share import Share
        data, settings = pickle.loads(open({str(scene)!r}, "rb").read())
        share = Share(data, settings, 1, 2)
        share.start()
        while not share.poll().done:
            time.sleep(0.05)
        snap = share.state().snapshot()
        share.close()
        assert np.isfinite(snap.image).all() and snap.image[..., :3].mean() > 0
        assert "addon" not in sys.modules and sys.modules["bpy"] is None
        print("ok", snap.samples)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ok")


def test_a_failing_worker_thread_stops_the_share_with_its_reason(client, box):
    """A share whose worker thread fails makes the render stop everywhere with that reason
    (issue 9 on a cluster), and the image keeps every share's sums."""
    s = settings("pt", spp=None, time=30.0)
    render = started(ClusterRender(box, s, client))
    try:
        victim = render.shares[0]
        client.run(_break_worker_thread, victim.future.key, workers=[victim.address])
        with pytest.raises(ClusterError, match="injected failure"):
            assert render.wait(30.0)
    finally:
        render.close()
    snap = render.snapshot()
    assert np.isfinite(snap.image).all() and snap.image[..., :3].mean() > 0


def _break_worker_thread(key, dask_worker=None):
    """On a worker: what Renderer._work does when a render thread raises (the error kept
    for wait(), every thread told to stop). render.py's test fails a real thread."""
    share = dask_worker.state.actors[key]
    share.renderer._errors.append(RuntimeError("injected failure"))
    share.renderer.cancel()


def test_a_killed_worker_loses_only_its_share(client, box):
    s = settings("pt", spp=None, time=10.0)
    render = started(ClusterRender(box, s, client))
    try:
        render.snapshot()  # a preview: each share's sums so far are pulled
        victim = render.shares[1].address
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        assert render.wait(60.0)
    finally:
        render.close()
    snap = render.snapshot()
    stats = render.stats()
    assert stats["cluster_lost_shares"] == 1
    assert victim in stats["cluster_message"] and "lost" in stats["cluster_message"]
    assert np.isfinite(snap.image).all() and snap.image[..., :3].mean() > 0
    client.wait_for_workers(2, timeout=60)  # the nanny's replacement, for any later test
