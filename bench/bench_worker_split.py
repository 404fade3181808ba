"""One path-tracing worker of a scene, driven by hand, every call timed by the thread's CPU
clock; prints ns per ray of each part and the worker's rays per CPU-second:

    .venv/bin/python bench/bench_worker_split.py SCENE [--seconds 3]

For an A/B of two builds of the core, run it alternately with PYTHONPATH pointing at each
build's `tempera` package (docs/BENCHMARKS.md, "Native speed").
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_speed import worker_split  # noqa: E402
from suite.renderers import open_scene  # noqa: E402
from tempera.native_scene import NativeScene  # noqa: E402


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene", help="a scene of scenes/, e.g. cornell_area")
    p.add_argument("--seconds", type=float, default=3.0)
    args = p.parse_args(argv)
    _, data = open_scene(args.scene)
    s = worker_split(NativeScene(data), args.seconds)
    print(f"{args.scene}: shading {s['shading_ns_per_ray']:.0f} ns/ray, occlusion_done "
          f"{s['occlusion_done_ns_per_path']:.0f} ns/path, embree {s['embree_ns_per_ray']:.0f} "
          f"ns/ray and {s['embree_ns_per_shadow_ray']:.0f} ns/shadow ray, core share "
          f"{s['core_share']:.2f}, {s['rays_per_cpu_second'] / 1e6:.2f} M rays per CPU-second")


if __name__ == "__main__":
    main()
