"""Bidirectional path tracing against the path tracer at equal wall time (issue 13's targets).

  .venv/bin/python bench/bdpt_vs_pt.py [--seconds S] [--seeds N] [--scenes a,b] [--out FILE]

For each scene: Tempera PT and BDPT with the same time budget, 2 threads, N seeds each
(interleaved, so that the machine's load falls on both alike), scored by relative MSE
against the scene's Cycles reference with the reference's noise removed
(tempera.metrics.relative_mse). Prints the median over seeds of each, their ratio, and the
CPU seconds each used (on a shared machine wall time buys unequal CPU); writes JSON.
Targets: BDPT <= 0.5x PT on indirect_door and caustic, <= 1.5x on cornell_area.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))

from suite.renderers import load_reference, open_scene, render_tempera  # noqa: E402
from tempera.metrics import relative_mse  # noqa: E402

TARGETS = {"indirect_door": 0.5, "caustic": 0.5, "cornell_area": 1.5}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--scenes", default=",".join(TARGETS))
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "bdpt_vs_pt.json")
    args = p.parse_args(argv)
    results = {}
    for name in args.scenes.split(","):
        ref, ref_var = load_reference(name)
        _, data = open_scene(name)
        runs = {"pt": [], "bdpt": []}
        for seed in range(args.seeds):
            for algorithm in ("pt", "bdpt"):
                out = render_tempera(data, algorithm, args.seconds, seed, args.threads)
                err = relative_mse(out.image, ref, reference_variance=ref_var)
                runs[algorithm].append({"seed": seed, "rel_mse": err, "wall": out.wall,
                                        "cpu": out.cpu, "spp": out.stats.get("spp")})
                print(f"{name} {algorithm} seed {seed}: relMSE {err:.4g}, wall {out.wall:.1f} s, "
                      f"cpu {out.cpu:.1f} s, {out.stats.get('spp', 0):.1f} spp", flush=True)
        med = {a: float(np.median([r["rel_mse"] for r in v])) for a, v in runs.items()}
        cpu = {a: float(np.median([r["cpu"] for r in v])) for a, v in runs.items()}
        ratio = med["bdpt"] / med["pt"] if med["pt"] > 0 else float("nan")
        target = TARGETS.get(name)
        verdict = "" if target is None else (" meets" if ratio <= target else " MISSES") + f" target {target}x"
        print(f"{name}: median relMSE pt {med['pt']:.4g}, bdpt {med['bdpt']:.4g}, ratio "
              f"{ratio:.3f}{verdict} (median cpu s: pt {cpu['pt']:.1f}, bdpt {cpu['bdpt']:.1f})",
              flush=True)
        results[name] = {"runs": runs, "median_rel_mse": med, "median_cpu": cpu, "ratio": ratio,
                         "target": target}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"seconds": args.seconds, "seeds": args.seeds,
                                    "threads": args.threads, "scenes": results}, indent=1))


if __name__ == "__main__":
    main()
