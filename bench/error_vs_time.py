"""Speed against accuracy: `make bench-quality` (`.venv/bin/python bench/error_vs_time.py`).

Renders each measurement scene with Tempera PT, PSSMLT, REMLT and Cycles at equal wall-time
budgets and several seeds, scores every render against the scene's Cycles reference
(relative MSE with the reference's noise removed, bright spots, bias of the image mean,
HDR-FLIP), runs REMLT's parameter studies on the hard scenes, and stores everything in
bench/results/quality.json. Then it draws the plots into docs/img/ and writes the
"Speed vs accuracy" section of docs/BENCHMARKS.md from that file alone.

  bench/error_vs_time.py                 the standard run (about 35 minutes on 2 cores)
  bench/error_vs_time.py --quick         a few minutes; results and report under out/, not docs/
  bench/error_vs_time.py --full          budgets 1-60 s (about 2.5 hours)
  bench/error_vs_time.py --report-only   plots and docs from the stored results
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT))
# An installed tempera (with its native core) wins; the source tree is the fallback.
sys.path.append(str(ROOT / "native"))

from suite import config as cfg  # noqa: E402

RESULTS = ROOT / "bench" / "results"
DOCS = ROOT / "docs"
QUICK_OUT = ROOT / "out" / "bench-quality-quick"


def floats(text):
    return tuple(float(x) for x in text.split(",") if x)


def names(text):
    return tuple(x for x in text.split(",") if x)


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="a few minutes (report under out/)")
    g.add_argument("--full", action="store_true", help="budgets 1-60 s, studies at 16 s")
    g.add_argument("--peers", action="store_true",
                   help="Mitsuba 3 beside Tempera and Cycles on three scenes (results "
                        "bench/results/quality_peers.json, docs/BENCHMARKS_PEERS.md)")
    p.add_argument("--report-only", action="store_true",
                   help="render nothing: plots and docs from the stored results")
    p.add_argument("--no-report", action="store_true", help="render and store, write no docs")
    p.add_argument("--resume", action="store_true",
                   help="keep the renders already in the results file, do the rest")
    p.add_argument("--results", type=Path, help="the results JSON (default: "
                   "bench/results/quality.json; with --quick, under out/)")
    p.add_argument("--docs", type=Path, help="the Markdown file to write the section into "
                   "(default: docs/BENCHMARKS.md; with --quick, under out/)")
    p.add_argument("--scenes", type=names, help=f"comma-separated, from {','.join(cfg.SCENES)}")
    p.add_argument("--algorithms", type=names, help=f"comma-separated, from {','.join(cfg.ALGORITHMS)}")
    p.add_argument("--budgets", type=floats, help="comma-separated seconds, e.g. 1,2,4")
    p.add_argument("--seeds", type=int, help="seeds per budget")
    p.add_argument("--study-budget", type=float)
    p.add_argument("--study-seeds", type=int)
    p.add_argument("--no-studies", action="store_true", help="skip the parameter studies")
    p.add_argument("--threads", type=int, help="render threads (default 2)")
    return p.parse_args(argv)


def config_from(args) -> cfg.Config:
    c = dataclasses.replace(cfg.PRESETS["quick" if args.quick else "full" if args.full else
                                        "peers" if args.peers else "standard"])
    for field, value in (("scenes", args.scenes), ("algorithms", args.algorithms),
                         ("budgets", args.budgets), ("seeds", args.seeds),
                         ("study_budget", args.study_budget), ("study_seeds", args.study_seeds),
                         ("threads", args.threads)):
        if value is not None:
            setattr(c, field, value)
    for s in c.scenes:
        if s not in cfg.SCENES:
            raise SystemExit(f"unknown scene '{s}' (choose from {', '.join(cfg.SCENES)})")
    for a in c.algorithms:
        if a not in cfg.ALGORITHMS:
            raise SystemExit(f"unknown algorithm '{a}' (choose from {', '.join(cfg.ALGORITHMS)})")
    if args.no_studies or "remlt" not in c.algorithms:
        c.studies = {}
    c.study_scenes = tuple(s for s in c.study_scenes if s in c.scenes)
    return c


def load_crops(results: Path) -> dict:
    import numpy as np
    path = results.with_name(results.stem + "_crops.npz")
    if not path.exists():
        return {}
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def report(results: Path, doc_path: Path, command: str) -> list[Path]:
    from suite import report as rep
    doc = json.loads(results.read_text())
    try:
        doc["results_file"] = str(results.resolve().relative_to(ROOT))
    except ValueError:  # outside the repository (tests): the name alone
        doc["results_file"] = results.name
    # Hand-written observations about a run live beside its results (NAME_notes.md) and
    # go into the section as they are, so that regenerating the docs keeps them.
    notes_path = results.with_name(results.stem + "_notes.md")
    notes = notes_path.read_text() if notes_path.exists() else ""
    return rep.write(doc, load_crops(results), doc_path, doc_path.parent / "img", command, notes)


def main(argv=None) -> int:
    args = parse(argv)
    results = args.results or (QUICK_OUT / "quality.json" if args.quick else
                               RESULTS / "quality_peers.json" if args.peers else
                               RESULTS / "quality.json")
    doc_path = args.docs or (QUICK_OUT / "BENCHMARKS.md" if args.quick else
                             DOCS / "BENCHMARKS_PEERS.md" if args.peers else DOCS / "BENCHMARKS.md")
    command = "make bench-quality" + (" BENCH_QUALITY_ARGS=--quick" if args.quick else
                                      " BENCH_QUALITY_ARGS=--full" if args.full else
                                      " BENCH_QUALITY_ARGS=--peers" if args.peers else "")
    if not args.report_only:
        from suite import runner
        c = config_from(args)
        print(f"{len(runner.jobs(c))} renders; results in {results}", file=sys.stderr, flush=True)
        runner.run(c, results, resume=args.resume,
                   log=lambda msg: print(msg, file=sys.stderr, flush=True))
    if not args.no_report:
        for path in report(results, doc_path, command):
            print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
