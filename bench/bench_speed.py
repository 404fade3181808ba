"""Issue 10's speed ratios, all measured in one run on this machine:

    .venv/bin/python bench/bench_speed.py [--seconds 4] [--rounds 2] [--no-mitsuba] [--json F]

Per scene (cornell_area, caustic, indirect_door; 128x128, their own max bounces):
1. One path-tracing worker driven by hand, as Renderer._drive drives it, every call timed by
   the thread's CPU clock: native shading (intersect_done) in ns per camera or bounce ray,
   the rest of the core (occlusion_done: shadow results, the film, new camera rays) per
   path, all of the core per traced ray (camera, bounce and shadow rays), and the worker's
   traced rays per CPU-second.
2. embreex alone, replaying the ray batches that worker traced (its first steps), on one
   thread: raw rays per CPU-second. The worker's rate over it is the share of embree's
   throughput the path tracer reaches (target >= 80%).
3. Tempera PT, REMLT and Mitsuba 3's path tracer (llvm_ad_rgb, bench/mitsuba) at a time
   budget with 2 threads, in turn within each round: samples per CPU-second (PT / Mitsuba,
   target >= 1.0) and traced rays per CPU-second (REMLT / PT, target >= 0.85).
CPU time, not wall time: on a shared machine other processes take cores away, which wall
time would charge to whichever renderer ran then. Medians over rounds; nothing here passes
or fails.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from bench_foundation import capture_ray_batches, machine_info, new_worker  # noqa: E402
from suite.renderers import open_scene, render_mitsuba, render_tempera  # noqa: E402
from tempera.native_scene import NativeScene  # noqa: E402

SCENES = ("cornell_area", "caustic", "indirect_door")
CAPTURE_STEPS = 300
THREADS = 2


def worker_split(scene: NativeScene, seconds: float) -> dict:
    """One PT worker's calls timed by thread CPU time (the render's own loop, by hand)."""
    clock = time.thread_time
    spent = {"intersect": 0.0, "intersect_done": 0.0, "occluded": 0.0, "occlusion_done": 0.0}
    worker = new_worker(scene)
    embree = scene.embree
    o, d = worker.ray_origins, worker.ray_directions
    so, sd, st = worker.shadow_origins, worker.shadow_directions, worker.shadow_tfar
    none = np.zeros(0, np.int32)
    begin = clock()
    n = worker.start()
    stopped = False
    while n:
        t0 = clock()
        prim = embree.run(o[:n], d[:n])
        t1 = clock()
        m = worker.intersect_done(prim)
        t2 = clock()
        occluded = embree.run(so[:m], sd[:m], dists=st[:m], query="OCCLUDED") if m else none
        t3 = clock()
        n = worker.occlusion_done(occluded)
        t4 = clock()
        for key, a, b in (("intersect", t0, t1), ("intersect_done", t1, t2),
                          ("occluded", t2, t3), ("occlusion_done", t3, t4)):
            spent[key] += b - a
        if not stopped and t4 - begin >= seconds:
            worker.stop()
            stopped = True
    total = clock() - begin
    stats = worker.stats()
    rays, shadow = int(stats["rays"]), int(stats["shadow_rays"])
    return {"cpu": total, "rays": rays, "shadow_rays": shadow,
            "shading_ns_per_ray": 1e9 * spent["intersect_done"] / rays,
            "occlusion_done_ns_per_path": 1e9 * spent["occlusion_done"] / int(stats["paths"]),
            "core_ns_per_traced_ray": 1e9 * (spent["intersect_done"] + spent["occlusion_done"])
                                      / (rays + shadow),
            "embree_ns_per_ray": 1e9 * spent["intersect"] / rays,
            "embree_ns_per_shadow_ray": 1e9 * spent["occluded"] / max(shadow, 1),
            "core_share": (spent["intersect_done"] + spent["occlusion_done"]) / total,
            "rays_per_cpu_second": (rays + shadow) / total}


def embree_raw(embree, batches, seconds: float) -> float:
    """embreex's rays per CPU-second replaying the captured batches on this thread."""
    clock = time.thread_time
    count, cpu = 0, 0.0
    while cpu < seconds:
        for o, d, so, sd, st in batches:
            t0 = clock()
            embree.run(o, d)
            if len(so):
                embree.run(so, sd, dists=st.copy(), query="OCCLUDED")
            cpu += clock() - t0
            count += len(o) + len(so)
    return count / cpu


def renders(data, seconds: float, rounds: int, mitsuba: bool) -> dict:
    """PT, REMLT and Mitsuba in turn, `rounds` times: per-CPU-second rates of each round."""
    out = {"pt": [], "remlt": [], "mitsuba": []}
    for r in range(rounds):
        for algorithm in ("pt", "remlt"):
            res = render_tempera(data, algorithm, seconds, seed=100 + r, threads=THREADS)
            out[algorithm].append({"samples_per_cpu_second": res.stats["spp"] * pixels(data) / res.cpu,
                                   "rays_per_cpu_second": res.stats["rays_per_second"] * res.wall / res.cpu,
                                   "cpu_per_wall": res.cpu / res.wall})
        if mitsuba:
            res = render_mitsuba(data, seconds, seed=100 + r, threads=THREADS)
            out["mitsuba"].append({"samples_per_cpu_second": res.stats["spp"] * pixels(data) / res.cpu,
                                   "cpu_per_wall": res.cpu / res.wall})
    return out


def pixels(data) -> int:
    return int(data.camera.width) * int(data.camera.height)


def median(rows: list, key: str) -> float:
    return statistics.median(r[key] for r in rows) if rows else float("nan")


def ratios(rows_a: list, rows_b: list, key_a: str, key_b: str) -> list:
    """Per-round ratios: the two renderers of one round saw the same load."""
    return [a[key_a] / b[key_b] for a, b in zip(rows_a, rows_b)]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=4.0, help="per render and per split")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--scenes", default=",".join(SCENES))
    p.add_argument("--no-mitsuba", action="store_true")
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    results = {"machine": machine_info(), "seconds": args.seconds, "rounds": args.rounds,
               "scenes": {}}
    for name in args.scenes.split(","):
        _, data = open_scene(name)
        scene = NativeScene(data)
        batches = capture_ray_batches(scene, CAPTURE_STEPS)
        splits = [worker_split(scene, args.seconds) for _ in range(args.rounds)]
        raw = [embree_raw(scene.embree, batches, args.seconds) for _ in range(args.rounds)]
        rend = renders(data, args.seconds, args.rounds, not args.no_mitsuba)
        r = {"split": splits, "embree_raw_rays_per_cpu_second": raw, "renders": rend,
             "pt_over_embree": [s["rays_per_cpu_second"] / e for s, e in zip(splits, raw)],
             "remlt_over_pt_rays": ratios(rend["remlt"], rend["pt"], "rays_per_cpu_second",
                                          "rays_per_cpu_second"),
             "pt_over_mitsuba_samples": ratios(rend["pt"], rend["mitsuba"], "samples_per_cpu_second",
                                               "samples_per_cpu_second")}
        results["scenes"][name] = r
        print(f"{name}: shading {median(splits, 'shading_ns_per_ray'):.0f} ns/ray, "
              f"occlusion_done {median(splits, 'occlusion_done_ns_per_path'):.0f} ns/path, "
              f"core {median(splits, 'core_ns_per_traced_ray'):.0f} ns/traced ray, "
              f"embree {median(splits, 'embree_ns_per_ray'):.0f} ns/ray; "
              f"PT / embreex raw {statistics.median(r['pt_over_embree']):.2f}; "
              f"REMLT / PT rays {statistics.median(r['remlt_over_pt_rays']):.2f}; "
              + (f"PT / Mitsuba samples {statistics.median(r['pt_over_mitsuba_samples']):.2f} "
                 f"(PT {median(rend['pt'], 'samples_per_cpu_second') / 1e6:.2f}, Mitsuba "
                 f"{median(rend['mitsuba'], 'samples_per_cpu_second') / 1e6:.2f} M samples/CPU-s)"
                 if rend["mitsuba"] else "no Mitsuba"), flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
