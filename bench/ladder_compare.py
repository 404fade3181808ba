"""Equal-time comparison of REMLT ladders against the path tracer and PSSMLT (issue 11).

Renders every (scene, configuration, seed) at one wall-time budget, interleaved (seed by
seed, configuration by configuration), so that a change in the machine's load spreads
over all configurations alike, and reports the median relMSE against each scene's Cycles
reference, as a ratio to Tempera PT's. Run it at one thread per render on a shared
machine, in a shell that first does `echo -15 > /proc/self/autogroup`:

    .venv/bin/python bench/ladder_compare.py --seconds 5 --seeds 8 --threads 1 \
        --out bench/results/ladder_5s.json

With --cpu, the budget is CPU seconds instead: each render is cancelled when the process
has spent that much CPU time on it (the process runs one render at a time), so that on a
machine loaded far beyond its cores every method receives the same work, whatever share of
a core it is given. A method's start-up costs (the bootstrap, the first generation) count
in its budget as they would in a wall-clock one.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from suite.renderers import KEPT_STATS, RenderOutput, load_reference, open_scene, render_tempera  # noqa: E402
from tempera.renderer import Renderer, RenderSettings  # noqa: E402
from tempera.image_io import read_exr  # noqa: E402
from tempera.metrics import relative_mse  # noqa: E402

SCENES = ("cornell_area", "caustic", "indirect_door", "glossy_interreflection", "veach-mis")
# veach-mis is a public scene kept outside the repository (see the lead's shared scenes).
EXTERNAL = {"veach-mis": ("shared/scenes/veach-mis/veach-mis.blend",
                          "shared/scenes/veach-mis/cycles_reference.exr")}
CONFIGS = {
    "pt": ("pt", {}),
    "pssmlt": ("pssmlt", {}),
    "remlt": ("remlt", {}),                                        # the defaults
    "remlt-equal": ("remlt", {"auto_split": False}),               # one path per level per step
    "remlt-geo": ("remlt", {"independent_level": False, "auto_split": False}),  # eps = b (0, 1, 4, 16)
    "remlt-ind": ("remlt", {"levels": 4, "eps": (1.0, 4.0, math.inf)}),
    "remlt-ind2": ("remlt", {"levels": 2, "eps": (math.inf,)}),
    "remlt-ind-adapt": ("remlt", {"levels": 4, "eps": (1.0, 4.0, math.inf), "adapt_rounds": 4}),
    "remlt-ind-steps": ("remlt", {"levels": 4, "eps": (1.0, 4.0, math.inf), "adapt_rounds": 4,
                                  "target_acceptance": 0.5}),
    "remlt-share50": ("remlt", {"levels": 4, "independent_level": True, "adapt_rounds": 4,
                                "independent_share": 0.5}),
    "remlt-share75": ("remlt", {"levels": 4, "independent_level": True, "adapt_rounds": 4,
                                "independent_share": 0.75}),
    # The weighted balance heuristic: a Metropolis sample counts as w independent ones.
    "remlt-w50": ("remlt", {"metropolis_weight": 0.5}),
    "remlt-w25": ("remlt", {"metropolis_weight": 0.25}),
    "remlt-w10": ("remlt", {"metropolis_weight": 0.1}),
    "remlt-s50": ("remlt", {"independent_share": 0.5}),
    "remlt-s50-w25": ("remlt", {"independent_share": 0.5, "metropolis_weight": 0.25}),
    "remlt-s75-w25": ("remlt", {"independent_share": 0.75, "metropolis_weight": 0.25}),
    "remlt-s75-w10": ("remlt", {"independent_share": 0.75, "metropolis_weight": 0.1}),
    # The automatic split (budget_split.h): share and weights chosen by the render.
    "remlt-auto": ("remlt", {"auto_split": True}),
}


def load(name: str, external_root: Path):
    import bpy
    from addon.export.render_depsgraph import export_for_render
    if name in EXTERNAL:
        blend, ref = (external_root / p for p in EXTERNAL[name])
        bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
        data = export_for_render(bpy.context.scene)
        pixels, channels, _ = read_exr(str(ref))
        index = {c: i for i, c in enumerate(channels)}
        mean = np.ascontiguousarray(pixels[..., [index[c] for c in "RGB"]])
        var = (np.ascontiguousarray(pixels[..., [index[f"var.{c}"] for c in "RGB"]])
               if "var.R" in index else None)
        return data, mean, var
    _, data = open_scene(name)
    mean, var = load_reference(name)
    return data, mean, var


def bright_spots(image, ref, ref_var, z: float = 4.0) -> int:
    """Bright spots whose threshold allows for the reference's own noise: a pixel counts when
    its luminance exceeds the reference's by more than the usual bright-spot margin
    (tempera.metrics.bright_spot_mask: Y_r + a tenth of the image mean) and by more than z
    of the reference's per-pixel standard deviations, so that a noisy reference pixel (a
    caustic's halo in a finite Cycles render) is not counted as the render's error."""
    from tempera.metrics import bright_spot_mask, luminance
    mask = bright_spot_mask(image, ref)
    if ref_var is not None:
        w = np.array([0.2126, 0.7152, 0.0722])
        # The channels' errors move together (one path carries all three): their standard
        # deviations add, the bound for fully correlated errors.
        sd = (np.sqrt(np.maximum(np.asarray(ref_var, np.float64), 0.0)) * w).sum(-1)
        mask &= luminance(image) - luminance(ref) > z * sd
    return int(mask.sum())


def render_cpu(data, algorithm: str, cpu_seconds: float, seed: int, threads: int,
               overrides: dict) -> RenderOutput:
    """A render stopped after cpu_seconds of this process's CPU time (a wall-clock cap of
    60x that keeps a starved render from running forever)."""
    settings = RenderSettings(algorithm=algorithm, time=60.0 * cpu_seconds, seed=seed,
                              threads=threads, **overrides)
    renderer = Renderer(data, settings)
    cpu0 = time.process_time()
    renderer.start()
    while not renderer.wait(0.01):
        if time.process_time() - cpu0 >= cpu_seconds:
            renderer.cancel()
            renderer.wait()
            break
    cpu = time.process_time() - cpu0
    snap = renderer.snapshot()
    stats = renderer.stats()
    kept = {k: stats[k] for k in KEPT_STATS + EXTRA_STATS if k in stats}
    return RenderOutput(snap.image[..., :3].copy(), renderer.elapsed, renderer.elapsed, cpu, kept)


EXTRA_STATS = ("effective_samples", "tempered_restarts", "extra_independent_samples", "generations",
               "independent_share", "mis_weights")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--first-seed", type=int, default=0, help="seeds first-seed .. first-seed + seeds - 1")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--scenes", nargs="+", default=list(SCENES))
    p.add_argument("--configs", nargs="+", default=list(CONFIGS))
    p.add_argument("--external-root", type=Path, default=ROOT.parents[1])
    p.add_argument("--out", type=Path)
    p.add_argument("--cpu", action="store_true", help="--seconds are CPU seconds per render")
    args = p.parse_args()
    results = []
    for name in args.scenes:
        data, ref, ref_var = load(name, args.external_root)
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            for config in args.configs:
                algorithm, overrides = CONFIGS[config]
                if args.cpu:
                    out = render_cpu(data, algorithm, args.seconds, seed, args.threads, dict(overrides))
                else:
                    out = render_tempera(data, algorithm, args.seconds, seed, args.threads, dict(overrides))
                err = relative_mse(out.image, ref, reference_variance=ref_var)
                row = {"scene": name, "config": config, "seed": seed, "relmse": err,
                       "bright_spots": bright_spots(out.image, ref, ref_var),
                       "wall": out.wall, "cpu": out.cpu,
                       "mean_ratio": float(out.image.mean() / ref.mean()),
                       **{k: out.stats.get(k) for k in ("spp", "acceptance", "swap_acceptance") + EXTRA_STATS}}
                results.append(row)
                print(json.dumps(row), flush=True)
    if args.out:
        args.out.write_text(json.dumps({"seconds": args.seconds, "cpu_budget": args.cpu,
                                        "threads": args.threads,
                                        "seeds": args.seeds, "time": time.ctime(),
                                        "results": results}, indent=1))
    print(summary(results))


def summary(results) -> str:
    """Median relMSE per scene and configuration, and its ratio to PT's: at equal wall time,
    and at equal CPU time (relMSE x CPU seconds, since relMSE falls as 1/time): on a shared
    machine the CPU a 5 s render receives varies by 2x, the second removes that."""
    configs = list(dict.fromkeys(r["config"] for r in results))
    lines = ["| scene | " + " | ".join(f"{c}" for c in configs) + " |",
             "|---|" + "---|" * len(configs)]
    for name in dict.fromkeys(r["scene"] for r in results):
        def med(c, cpu=False):
            v = [r["relmse"] * (r["cpu"] if cpu else 1.0) for r in results
                 if r["scene"] == name and r["config"] == c]
            return float(np.median(v)) if v else float("nan")
        cells = []
        for c in configs:
            cells.append(f"{med(c):.4g} ({med(c) / med('pt'):.2f}; cpu {med(c, True) / med('pt', True):.2f})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("\nEach cell: median relMSE (x PT at equal wall time; cpu: x PT at equal CPU time).")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
