"""The foundation benchmark's measurements still run: tiny budgets, finite positive outputs.

Not a performance test: it only guards bench/bench_foundation.py against API drift.
"""
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import bench_foundation as bench  # noqa: E402

TINY = 0.2  # seconds per measurement


def assert_positive(values: dict, *keys):
    for k in keys:
        assert math.isfinite(values[k]) and values[k] > 0, (k, values[k])


@pytest.fixture(scope="module")
def cornell():
    data = bench.open_cornell()
    return data, bench.NativeScene(data)


def test_tempera_throughput(cornell):
    data, _ = cornell
    r = bench.tempera_throughput(data, threads=1, seconds=TINY)
    assert_positive(r, "samples_per_second", "rays_per_second", "seconds", "rays_per_cpu_second")


def test_embree_replays_captured_batches(cornell):
    _, scene = cornell
    batches = bench.capture_ray_batches(scene, steps=5)
    assert len(batches) == 5 and bench.batch_rays(batches) > 0
    for threads in (1, 2):
        r = bench.embree_throughput(scene.embree, batches, threads, seconds=TINY)
        assert_positive(r, "rays_per_second", "seconds", "rays_per_cpu_second")


def test_worker_time_split_adds_up(cornell):
    _, scene = cornell
    r = bench.worker_time_split(scene, seconds=TINY)
    assert_positive(r, "rays_per_second", "rays_per_step")
    assert_positive(r["share"], *bench.SPLIT_PARTS)
    assert_positive(r["ns_per_ray"], *bench.SPLIT_PARTS)
    assert r["share"]["Python overhead"] >= 0
    assert sum(r["share"].values()) == pytest.approx(1.0)


def test_cycles_throughput():
    r = bench.cycles_throughput(threads=1, seconds=TINY)
    assert_positive(r, "samples_per_second", "net_samples_per_second", "one_sample_seconds",
                    "cpu_per_wall")


def test_first_image_on_a_small_generated_scene():
    r = bench.first_image(segments=64, rings=32)
    assert r["triangles"] == 2 * 64 * 32
    assert_positive(r, "export", "build", "snapshot", "total", "image_mean")
    assert all(math.isfinite(t) and t >= 0 for t in r["build_parts"].values())
    assert math.isfinite(r["bytes_per_triangle"])


def test_report_renders_every_table():
    budget = bench.Budget(tempera=TINY, capture_steps=3, embree=TINY, split=TINY, cycles=TINY,
                          big_segments=32, big_rings=16, rounds=2)
    results = bench.run_all(budget, log=lambda message: None)
    text = bench.markdown(results, bench.COMMAND)
    for heading in ("## Throughput", "### Machine", "### Cornell box: Tempera against embreex",
                    "### Cornell box: Tempera against Cycles", "### One worker's time",
                    "### 1M-triangle scene"):
        assert heading in text
    assert "nan" not in bench.report(results).lower()


def test_the_section_keeps_the_rest_of_the_file(tmp_path):
    doc = tmp_path / "BENCHMARKS.md"
    other = "<!-- other: begin -->\n## Speed vs accuracy\n<!-- other: end -->\n"
    doc.write_text("# Benchmarks\n\n## Throughput\n\n(The throughput sections, written by "
                   "`make bench`, go here.)\n\n" + other)
    for run in ("first", "second"):
        bench.insert_section(doc, f"{bench.BEGIN}\n{run} run\n{bench.END}\n")
        text = doc.read_text()
        assert text.startswith("# Benchmarks\n") and other in text
        assert text.count(bench.BEGIN) == 1 and f"{run} run" in text
        assert "go here" not in text
