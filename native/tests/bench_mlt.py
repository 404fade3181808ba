"""Throughput of PT, PSSMLT and REMLT on the same analytic scene (not a test).

    python native/tests/bench_mlt.py [--size 128] [--spp 32] [--threads 1 2] [--scene cornell_box]

Prints rays/s and samples (PT) or mutations (MLT) per second, and the Metropolis rates.
"""
from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import mlt_scenes  # noqa: E402
from tempera.renderer import Renderer, RenderSettings  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scene", default="cornell_box")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--spp", type=int, default=32)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--algorithms", nargs="+", default=["pt", "pssmlt", "remlt"])
    p.add_argument("--chains", type=int, default=4096)
    p.add_argument("--repeat", type=int, default=1)
    args = p.parse_args()
    data = getattr(mlt_scenes, args.scene)(size=args.size)
    for threads in args.threads:
        base = None
        for alg in args.algorithms:
            best = None
            for _ in range(args.repeat):
                r = Renderer(data, RenderSettings(algorithm=alg, spp=args.spp, threads=threads, seed=1,
                                                  chains=args.chains))
                r.run()
                s = r.stats()
                if best is None or s["rays_per_second"] > best["rays_per_second"]:
                    best = s
            s = best
            rate = s["rays_per_second"]
            base = base or rate
            line = (f"{args.scene} {args.size}^2 threads={threads} {alg:7s} "
                    f"rays/s={rate / 1e6:6.2f}M ({100 * rate / base:5.1f}% of {args.algorithms[0]}) "
                    f"paths/s={s['samples_per_second'] / 1e6:5.2f}M")
            if alg != "pt":
                line += (f" mutations/s={s['mutations_per_second'] / 1e6:5.2f}M"
                         f" accept={[round(a, 3) for a in s['acceptance']]}"
                         f" swap={[round(a, 3) for a in s['swap_acceptance']]}"
                         f" b={s['b']:.4g}+-{s['b_stderr']:.2g}")
            print(line, flush=True)


if __name__ == "__main__":
    main()
