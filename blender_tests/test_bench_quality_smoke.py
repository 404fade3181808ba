"""The speed-versus-accuracy suite still runs: tiny budgets, one seed, finite metrics.

Not a quality test: it guards bench/error_vs_time.py and bench/suite/ against API drift
(renderer settings, metrics, the Cycles path, the report).
"""
import json
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import error_vs_time  # noqa: E402

TINY = "0.2"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_quality")
    path = out / "quality.json"
    error_vs_time.main(["--scenes", "caustic", "--algorithms", "pt,remlt,cycles",
                        "--budgets", TINY, "--seeds", "1", "--no-studies",
                        "--results", str(path), "--no-report"])
    return path


def test_every_render_is_scored(results):
    doc = json.loads(results.read_text())
    records = doc["records"]
    assert sorted(r["algorithm"] for r in records) == ["cycles", "pt", "remlt"]
    for r in records:
        assert r["finite"], r
        for k in ("rel_mse", "rel_mse_raw", "bias", "flip", "wall", "cpu"):
            assert r[k] is not None and math.isfinite(r[k]), (k, r)
        assert r["bright_spots"] >= 0 and r["rel_mse_raw"] > 0 and 0 <= r["flip"] <= 1
        assert r["wall"] >= 0.15, r   # the budget was spent, not skipped
    assert doc["machine"]["cores"] and doc["defaults"]["levels"] >= 1


def test_report_writes_the_section(results, tmp_path):
    pytest.importorskip("matplotlib")
    md = tmp_path / "BENCHMARKS.md"
    written = error_vs_time.report(results, md, "test")
    text = md.read_text()
    assert text.count("## Speed vs accuracy") == 1 and "## Throughput" in text
    assert all(p.exists() for p in written)
    # A second report replaces the section instead of appending another.
    error_vs_time.report(results, md, "test")
    assert md.read_text().count("## Speed vs accuracy") == 1
