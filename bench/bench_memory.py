"""Peak memory of a render at 1920x1080 against its sample budget (issue 9, item 3).

Each measurement runs in its own process (peak RSS, VmHWM, is per process): the Cornell box
at 1920x1080, one algorithm, one spp, stopped by a short time budget, since what grows with
the budget is allocated when the render starts. Prints one JSON line per run, and a table:

    .venv/bin/python bench/bench_memory.py [--spp 64 1024] [--seconds 8] [--threads 2]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cornell_area.blend"


def measure(algorithm: str, spp: int, seconds: float, threads: int) -> dict:
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "bench"))
    sys.path.append(str(ROOT / "native"))
    import bpy
    from addon.export import export_scene
    from bench_foundation import status_kib
    from tempera.renderer import Renderer, RenderSettings
    bpy.ops.wm.open_mainfile(filepath=str(SCENE), load_ui=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    scene.render.resolution_percentage = 100
    data = export_scene(bpy.context.evaluated_depsgraph_get())
    before = status_kib("VmRSS")
    r = Renderer(data, RenderSettings(algorithm=algorithm, spp=spp, time=seconds, threads=threads))
    r.run()
    stats = r.stats()
    pixels = 1920 * 1080
    peak = status_kib("VmHWM")
    return {"algorithm": algorithm, "spp": spp, "seconds": seconds, "threads": threads,
            "peak_rss_mb": peak / 1024, "rss_before_render_mb": before / 1024,
            "render_bytes_per_pixel": (peak - before) * 1024 / pixels,
            "paths": int(stats.get("samples", 0))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spp", type=int, nargs="+", default=[64, 1024])
    p.add_argument("--algorithms", nargs="+", default=["pt", "pssmlt", "remlt"])
    p.add_argument("--seconds", type=float, default=8.0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--one", nargs=2, metavar=("ALGORITHM", "SPP"), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(measure(args.one[0], int(args.one[1]), args.seconds, args.threads)))
        return
    rows = []
    for spp in args.spp:
        for algorithm in args.algorithms:
            out = subprocess.run([sys.executable, __file__, "--one", algorithm, str(spp),
                                  "--seconds", str(args.seconds), "--threads", str(args.threads)],
                                 check=True, capture_output=True, text=True).stdout
            rows.append(json.loads(out.strip().splitlines()[-1]))
            print(json.dumps(rows[-1]), flush=True)
    pt = {r["spp"]: r["peak_rss_mb"] for r in rows if r["algorithm"] == "pt"}
    print("\n| algorithm | spp | peak RSS (MB) | x PT | render bytes / pixel |\n|---|---|---|---|---|")
    for r in rows:
        ratio = r["peak_rss_mb"] / pt[r["spp"]] if r["spp"] in pt else float("nan")
        print(f"| {r['algorithm']} | {r['spp']} | {r['peak_rss_mb']:.0f} | {ratio:.2f} | "
              f"{r['render_bytes_per_pixel']:.0f} |")


if __name__ == "__main__":
    main()
