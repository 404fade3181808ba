"""One frame on a Dask LocalCluster of 2 single-threaded workers against one process of 2
threads, at the same wall time (issue 14), and the bytes a cluster moves at 1920x1080.

The scene is cornell_area.blend, exported once with bpy. For each seed, the cluster renders
with a time budget per share; its whole wall time (the scene scattered and each share built,
the render, the films gathered and merged) is then the one process's time budget, so the
cluster pays its own overhead. Both are compared with one long reference render (relative
MSE, tempera.metrics); the ratio's median over the seeds is the target (1.0 +- 0.15).
Then the sizes: the scene's pickle, and one share's films at 1920x1080 for PT and REMLT.

    .venv/bin/python bench/bench_cluster.py [--seconds 4] [--seeds 5] [--size 128]
    [--algorithm pt] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cornell_area.blend"


def export(width: int, height: int):
    sys.path.insert(0, str(ROOT))
    import bpy
    from addon.export import export_scene
    bpy.ops.wm.open_mainfile(filepath=str(SCENE), load_ui=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    return export_scene(bpy.context.evaluated_depsgraph_get())


def cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def quality(args, client) -> dict:
    from tempera.cluster import ClusterRender
    from tempera.metrics import relative_mse
    from tempera.renderer import Renderer, RenderSettings

    data = export(args.size, args.size)
    ref_settings = RenderSettings(algorithm="pt", spp=args.reference_spp, threads=2, seed=10**6)
    reference = Renderer(data, ref_settings).run()
    rows = []
    for seed in range(args.seeds):
        s = RenderSettings(algorithm=args.algorithm, time=args.seconds, seed=seed)
        wall0, cpu0 = time.perf_counter(), cpu_seconds()
        render = ClusterRender(data, s, client)
        snap = render.run()
        wall = time.perf_counter() - wall0
        cluster_stats = render.stats()
        local = Renderer(data, RenderSettings(algorithm=args.algorithm, time=wall, seed=seed,
                                              threads=2))
        local_snap = local.run()
        row = {
            "seed": seed, "wall_seconds": wall, "client_cpu_seconds": cpu_seconds() - cpu0,
            "cluster_relmse": relative_mse(snap.image[..., :3], reference.image[..., :3]),
            "local_relmse": relative_mse(local_snap.image[..., :3], reference.image[..., :3]),
            "cluster_samples": cluster_stats["samples"], "local_samples": local.stats()["samples"],
            "overhead_seconds": cluster_stats["cluster_seconds"],
        }
        row["relmse_ratio"] = row["cluster_relmse"] / row["local_relmse"]
        rows.append(row)
        print(json.dumps(row), flush=True)
    return {"algorithm": args.algorithm, "size": args.size, "seconds": args.seconds,
            "reference_spp": args.reference_spp,
            "median_relmse_ratio": float(np.median([r["relmse_ratio"] for r in rows])),
            "median_samples_ratio": float(np.median([r["cluster_samples"] / r["local_samples"]
                                                     for r in rows])),
            "rows": rows}


def sizes() -> dict:
    """Bytes per share (its films, pickled as Dask sends them) and of the scene, at 1080p."""
    from tempera.cluster_state import state_of
    from tempera.renderer import Renderer, RenderSettings

    data = export(1920, 1080)
    out = {"pixels": 1920 * 1080, "scene_pickle_bytes": len(pickle.dumps(data, protocol=5))}
    for algorithm in ("pt", "remlt"):
        r = Renderer(data, RenderSettings(algorithm=algorithm, spp=1, threads=1, chains=256))
        r.run()
        t0 = time.perf_counter()
        state = state_of(r)
        read = time.perf_counter() - t0
        t0 = time.perf_counter()
        blob = pickle.dumps(state, protocol=5)
        pickled = time.perf_counter() - t0
        from tempera.cluster_state import merge
        t0 = time.perf_counter()
        merge([state, state]).snapshot()
        merged = time.perf_counter() - t0
        out[algorithm] = {"state_bytes": state.nbytes, "pickle_bytes": len(blob),
                          "bytes_per_pixel": state.nbytes / out["pixels"],
                          "read_seconds": read, "pickle_seconds": pickled,
                          "merge_two_and_snapshot_seconds": merged}
        print(json.dumps({algorithm: out[algorithm]}), flush=True)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=4.0)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--reference-spp", type=int, default=4096)
    p.add_argument("--algorithm", default="pt")
    p.add_argument("--no-sizes", action="store_true")
    p.add_argument("--json")
    args = p.parse_args()
    from tempera.cluster import connect

    t0 = time.perf_counter()
    client = connect(workers=2, threads_per_worker=1)
    startup = time.perf_counter() - t0
    print(json.dumps({"local_cluster_start_seconds": startup}), flush=True)
    try:
        result = {"local_cluster_start_seconds": startup, "quality": quality(args, client)}
    finally:
        cluster = client.cluster
        client.close()
        cluster.close()
    if not args.no_sizes:
        result["sizes_1080p"] = sizes()
    print(json.dumps({k: v for k, v in result["quality"].items() if k != "rows"}))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
