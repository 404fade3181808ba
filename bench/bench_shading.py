"""The compiled shader graph's cost: a textureless scene against the core before it.

    .venv/bin/python bench/bench_shading.py --baseline SITE [--spp 64] [--rounds 3]

SITE is a directory where the previous core is installed (e.g. `pip install --target SITE`
of main before the shader graph). The Cornell box (every material constant, so every one
folds to constant lobes) renders in child processes that alternate ABAB between this core
and the baseline, and the report is the ratio of their samples per second (CPU time) from
this one run. A third variant forces every material through the per-hit program (its lobes
computed from a shading input times 0) to show what the interpreter costs when it runs.
Run it in a shell that did `echo -15 > /proc/self/autogroup` on a shared machine.
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "cornell_area.blend")

CHILD = r"""
import json, pickle, resource, sys, time
site, path, spp, per_hit = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == '1'
if site:
    sys.path.insert(0, site)
from tempera.renderer import Renderer, RenderSettings
with open(path, 'rb') as f:
    data = pickle.load(f)
if per_hit:
    from tempera import _core
    from tempera.shading import Op, Program
    from dataclasses import replace
    for m in data.materials:
        p = Program()
        n = p.emit(Op.Input, 3, mode=_core.InputKind.NORMAL, widths=(0, 0, 0), reads_point=True)
        m.lobes = [replace(l, color=p.emit(Op.MathVec, 3, n, (0.0,) * 3, tuple(l.color),
                                           mode=_core.MathOp.MULTIPLY_ADD, widths=(3, 3, 3)))
                   for l in m.lobes]
        m.program = p
r = Renderer(data, RenderSettings(spp=spp, seed=1, threads=2))
t0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
r.run()
t1, c1 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
samples = spp * data.camera.width * data.camera.height
print(json.dumps({"wall": t1 - t0, "cpu": cpu, "samples_per_cpu_second": samples / cpu}))
"""


def export(path):
    sys.path.insert(0, ROOT)
    sys.path.append(os.path.join(ROOT, "native"))
    import bpy
    from addon.export.render_depsgraph import export_for_render
    bpy.ops.wm.open_mainfile(filepath=SCENE, load_ui=False)
    data = export_for_render(bpy.context.scene)
    with open(path, "wb") as f:
        pickle.dump(data, f)


def run(site, path, spp, per_hit=False):
    out = subprocess.run([sys.executable, "-c", CHILD, site, path, str(spp), "1" if per_hit else "0"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", required=True)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "scene.pickle")
        export(path)
        new, old, hit = [], [], []
        for _ in range(args.rounds):          # ABBA keeps drift out of the ratio
            new.append(run("", path, args.spp))
            old.append(run(args.baseline, path, args.spp))
            old.append(run(args.baseline, path, args.spp))
            new.append(run("", path, args.spp))
            hit.append(run("", path, args.spp, per_hit=True))
    rate = lambda rs: statistics.median(r["samples_per_cpu_second"] for r in rs)  # noqa: E731
    result = {"scene": "cornell_area", "spp": args.spp,
              "new_samples_per_cpu_s": rate(new), "baseline_samples_per_cpu_s": rate(old),
              "ratio_new_over_baseline": rate(new) / rate(old),
              "per_hit_program_over_constant": rate(hit) / rate(new)}
    print(json.dumps(result, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
