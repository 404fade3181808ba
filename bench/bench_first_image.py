"""The generated 1M-triangle scene of bench_foundation, export to first image, timed by
CPU time (all threads) as well as wall time, so that a loaded machine still compares:

    .venv/bin/python bench/bench_first_image.py [--rounds 3]

For an A/B, run it alternately in two checkouts (docs/BENCHMARKS.md, "Native speed").
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import bench_foundation as bf  # noqa: E402


def first_image_cpu(segments: int = 1000, rings: int = 500) -> dict:
    import bpy

    bf.build_big_scene(segments, rings)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    bf.release_free_memory()
    t0, c0 = time.perf_counter(), time.process_time()
    data = bf.export_scene(depsgraph)
    t1, c1 = time.perf_counter(), time.process_time()
    renderer = bf.Renderer(data, bf.RenderSettings(spp=1))
    t2, c2 = time.perf_counter(), time.process_time()
    renderer.run()
    t3, c3 = time.perf_counter(), time.process_time()
    return {"export_cpu": c1 - c0, "build_cpu": c2 - c1, "run_cpu": c3 - c2,
            "cpu": c3 - c0, "wall": t3 - t0, "export_wall": t1 - t0, "build_wall": t2 - t1}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args(argv)
    for _ in range(args.rounds):
        print(json.dumps({k: round(v, 3) for k, v in first_image_cpu().items()}), flush=True)


if __name__ == "__main__":
    main()
