"""Renders one exported scene with Mitsuba 3: at a sample count, or for a time budget.

Runs in Mitsuba's venv with bench/mitsuba/env.sh sourced (bench/suite calls it so):
    bench/mitsuba/.venv/bin/python bench/mitsuba/render.py SCENE.npz OUT.npy \\
        [--spp N | --seconds S] [--seed K] [--threads T] [--variant llvm_ad_rgb]
A time budget renders passes of --pass-spp samples with fresh seeds until it is spent and
averages them (Mitsuba has no time limit); the first pass, which compiles the kernels, is
run and discarded before the clock starts, as Cycles' and Tempera's set-up are excluded.
Prints one JSON line: wall and process CPU seconds of the timed part, spp, samples/s.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import translate  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("scene")
    p.add_argument("out")
    p.add_argument("--spp", type=int)
    p.add_argument("--seconds", type=float)
    p.add_argument("--pass-spp", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--variant", default="llvm_ad_rgb")
    args = p.parse_args()

    import drjit as dr
    import mitsuba as mi
    mi.set_variant(args.variant)
    import spot_sphere
    spot_sphere.register()
    dr.set_thread_count(args.threads)
    header, arrays = translate.load(args.scene)
    with tempfile.TemporaryDirectory() as directory:
        chunk = args.spp if args.spp else args.pass_spp
        scene_desc, warnings = translate.scene_dict(mi, header, arrays, directory, spp=chunk)
        for w in warnings:
            print("warning:", w, file=sys.stderr)
        scene = mi.load_dict(scene_desc)
        seed_base = args.seed * 1_000_003
        if args.spp:
            cpu0, t0 = time.process_time(), time.perf_counter()
            image = np.array(mi.render(scene, spp=args.spp, seed=seed_base), np.float64)
            passes, spp = 1, args.spp
        else:
            np.array(mi.render(scene, spp=chunk, seed=seed_base + 999_999))  # compile, discard
            cpu0, t0 = time.process_time(), time.perf_counter()
            total, passes = None, 0
            while passes == 0 or time.perf_counter() - t0 < args.seconds:
                img = np.array(mi.render(scene, spp=chunk, seed=seed_base + passes), np.float64)
                total = img if total is None else total + img
                passes += 1
            image, spp = total / passes, passes * chunk
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    np.save(args.out, image[..., :3].astype(np.float32))
    pixels = header["width"] * header["height"]
    print(json.dumps({"wall": wall, "cpu": cpu, "spp": spp, "passes": passes,
                      "samples_per_second": spp * pixels / wall, "variant": args.variant}))


if __name__ == "__main__":
    main()
