"""Runs the suite: every render of a preset, its metrics, and the JSON results file.

Each render is scored against the scene's Cycles reference with tempera.metrics:
- rel_mse: relative_mse with the reference's variance subtracted (its noise removed);
  rel_mse_raw without that correction;
- bright_spots: bright_spot_count (pixels at least twice as bright as the reference plus
  a tenth of its mean; see tempera.metrics.bright_spot_count);
- bias: the relative bias of the image's mean luminance (mean_bias().relative);
- flip: mean HDR-FLIP, with the fixed exposure range config.FLIP_FIXED_EXPOSURES on the
  scenes in config.FIXED_FLIP_SCENES (the caustic), with FLIP's own range elsewhere.

The file is rewritten after every render, so an interrupted run keeps what it measured
and `--resume` continues it.
"""
from __future__ import annotations

import datetime
import importlib.metadata
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from . import config as cfg
from . import renderers
from tempera import metrics
from tempera.renderer import RenderSettings

SEED_BASE = 1000   # the references use Cycles seeds 0..7: stay clear of them
STUDY_PARAMS = ("levels", "eps_ratio", "eps", "exchange_interval", "large_step_prob", "s1",
                "s2", "combine", "chains")


def seeds(n: int) -> list[int]:
    return [SEED_BASE + i for i in range(n)]


def mlt_defaults() -> dict:
    d = RenderSettings()
    return {f.name: getattr(d, f.name) for f in fields(d) if f.name in STUDY_PARAMS}


def key(scene, algorithm, budget, seed, params) -> str:
    return json.dumps([scene, algorithm, float(budget), int(seed), params], sort_keys=True)


def record_key(r: dict) -> str:
    return key(r["scene"], r["algorithm"], r["budget"], r["seed"], r["params"])


def jobs(c: cfg.Config) -> list[dict]:
    """Every render of the preset, grouped by scene, without duplicates.

    A study point whose value is the default is the default REMLT render (params {}), so
    it is shared with the error-versus-time runs at the same budget and seed."""
    defaults = mlt_defaults()
    out, seen = [], set()

    def add(scene, algorithm, budget, seed, params, role):
        k = key(scene, algorithm, budget, seed, params)
        if k not in seen:
            seen.add(k)
            out.append(dict(scene=scene, algorithm=algorithm, budget=float(budget), seed=seed,
                            params=params, role=role))

    for scene in c.scenes:
        for budget in c.budgets:
            for seed in seeds(c.seeds):
                for algorithm in c.algorithms:
                    add(scene, algorithm, budget, seed, {}, "time")
        if scene in c.study_scenes:
            for name, values in c.studies.items():
                for value in values:
                    params = {} if value == defaults[name] else {name: value}
                    for seed in seeds(c.study_seeds):
                        add(scene, "remlt", c.study_budget, seed, params, "study")
    return out


def score(image, ref, ref_var, fixed_flip: bool = False) -> dict:
    """The metrics of one render. FLIP runs once (it is the slow one): with the fixed
    exposure range when fixed_flip (the caustic scene), with FLIP's own range otherwise."""
    a = np.asarray(image, np.float64)
    finite = bool(np.isfinite(a).all())
    a = np.nan_to_num(a, nan=0.0, posinf=0.0, neginf=0.0)
    bias = metrics.mean_bias(a, ref, var_r=ref_var)
    lo, hi = cfg.FLIP_FIXED_EXPOSURES
    flip_range = dict(start_exposure=lo, stop_exposure=hi) if fixed_flip else {}
    return {
        "finite": finite,
        "rel_mse": metrics.relative_mse(a, ref, reference_variance=ref_var),
        "rel_mse_raw": metrics.relative_mse(a, ref),
        "bright_spots": metrics.bright_spot_count(a, ref),
        "bias": bias.relative,
        "bias_z_reference": bias.z,
        "flip": metrics.mean_hdr_flip(a, ref, **flip_range),
        "flip_range": f"fixed {lo:g}..{hi:g} stops" if fixed_flip else "FLIP's own",
    }


def crop_origin(ref: np.ndarray, size: int) -> tuple[int, int]:
    """The top-left corner of the size x size window around the reference's brightest
    region (the caustic's focus): the maximum of a box-filtered luminance."""
    y = metrics.luminance(ref)
    h, w = y.shape
    k = max(1, size // 3)
    c = np.cumsum(np.cumsum(np.pad(y, ((1, 0), (1, 0))), 0), 1)
    box = c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]
    cy, cx = np.unravel_index(np.argmax(box), box.shape)
    cy, cx = cy + k // 2, cx + k // 2
    oy = int(np.clip(cy - size // 2, 0, h - size))
    ox = int(np.clip(cx - size // 2, 0, w - size))
    return oy, ox


def machine() -> dict:
    def version(dist):
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=renderers.ROOT, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, cwd=renderers.ROOT).stdout.strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "blender (bpy)": renderers.bpy.app.version_string,
        "numpy": version("numpy"),
        "embreex": version("embreex"),
        "flip-evaluator": version("flip-evaluator"),
        "tempera-render": version("tempera-render"),
        "git commit": commit,
    }


def dumps(doc: dict) -> str:
    """JSON with one record per line: small, and diffs show which renders changed."""
    head = {k: v for k, v in doc.items() if k != "records"}
    text = json.dumps(head, indent=1)[:-2]
    records = ",\n".join("  " + json.dumps(r, separators=(",", ":")) for r in doc.get("records", []))
    return text + ',\n "records": [\n' + records + "\n ]\n}\n"


def _write(path: Path, doc: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(dumps(doc))
    os.replace(tmp, path)


def _round(x):
    if isinstance(x, float):
        return float(f"{x:.6g}") if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _round(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_round(v) for v in x]
    return x


def todo_remaining(todo, done) -> bool:
    return any(key(j["scene"], j["algorithm"], j["budget"], j["seed"], j["params"]) not in done
               for j in todo)


def run(c: cfg.Config, results: Path, resume: bool = False, log=print) -> dict:
    """Render every job of c, score it, and keep the results in the JSON file `results`."""
    results.parent.mkdir(parents=True, exist_ok=True)
    crops_path = results.with_name(results.stem + "_crops.npz")
    done = {}
    crops = {}
    previous_crop = None
    previous_run, previous_seconds = {}, 0.0   # a resumed run: its first part's clock
    previous_commit = None
    if resume and results.exists():
        old = json.loads(results.read_text())
        done = {record_key(r): r for r in old.get("records", [])}
        previous_crop = old.get("crop")
        previous_run = {k: old[k] for k in ("started", "load_before") if k in old}
        previous_commit = old.get("machine", {}).get("git commit")
        previous_seconds = float(old.get("wall_seconds", old.get("elapsed_so_far", 0.0)))
        if crops_path.exists():
            with np.load(crops_path) as z:
                crops = {k: z[k] for k in z.files}
    todo = jobs(c)
    doc = {
        "preset": c.name,
        "config": asdict(c),
        "defaults": mlt_defaults(),
        "flip_fixed_exposures": list(cfg.FLIP_FIXED_EXPOSURES),
        "machine": machine(),
        "started": datetime.datetime.now().isoformat(timespec="seconds"),
        "load_before": list(os.getloadavg()),
        "records": [],
    }
    if previous_crop:
        doc["crop"] = previous_crop
    doc.update(previous_run)
    commit = doc["machine"]["git commit"]
    if previous_commit and not commit.startswith(previous_commit.split(" ")[0]) \
            and todo_remaining(todo, done):
        doc["machine"]["git commit"] = f"{previous_commit}, resumed at {commit}"
    elif previous_commit:
        doc["machine"]["git commit"] = previous_commit
    t_start = time.perf_counter() - previous_seconds
    crop_seed = seeds(1)[0]
    current = None
    for i, job in enumerate(todo):
        k = key(job["scene"], job["algorithm"], job["budget"], job["seed"], job["params"])
        if k in done:
            doc["records"].append(done[k])
            continue
        if current != job["scene"]:
            current = job["scene"]
            scene, data = renderers.open_scene(current)
            ref, ref_var = renderers.load_reference(current)
            if current == c.crop_scene:
                oy, ox = crop_origin(ref, c.crop_size)
                doc["crop"] = {"scene": current, "origin": [oy, ox], "size": c.crop_size,
                               "budget": c.study_budget, "seed": crop_seed,
                               "file": crops_path.name}
                crops["reference"] = ref[oy:oy + c.crop_size, ox:ox + c.crop_size].astype(np.float16)
        if job["algorithm"] == "cycles":
            out = renderers.render_cycles(scene, job["budget"], job["seed"], c.threads)
        elif job["algorithm"] == "mitsuba":
            out = renderers.render_mitsuba(data, job["budget"], job["seed"], c.threads)
        else:
            out = renderers.render_tempera(data, job["algorithm"], job["budget"], job["seed"],
                                           c.threads, job["params"])
        m = score(out.image, ref, ref_var, fixed_flip=job["scene"] in cfg.FIXED_FLIP_SCENES)
        rec = {**{k2: job[k2] for k2 in ("scene", "algorithm", "budget", "seed", "params", "role")},
               "wall": out.wall, "render_time": out.render_time, "cpu": out.cpu,
               **m, "stats": out.stats}
        doc["records"].append(_round(rec))
        if (job["scene"] == c.crop_scene and job["role"] == "time" and not job["params"]
                and job["budget"] == c.study_budget and job["seed"] == crop_seed):
            oy, ox = doc["crop"]["origin"]
            s = c.crop_size
            crops[job["algorithm"]] = out.image[oy:oy + s, ox:ox + s].astype(np.float16)
            crops[job["algorithm"] + "_mask"] = metrics.bright_spot_mask(out.image, ref)[oy:oy + s, ox:ox + s]
            np.savez_compressed(crops_path, **crops)
        doc["elapsed_so_far"] = time.perf_counter() - t_start
        _write(results, doc)
        p = "".join(f" {n}={v}" for n, v in job["params"].items())
        log(f"[{i + 1}/{len(todo)} {time.perf_counter() - t_start:6.0f}s] {job['scene']} "
            f"{job['algorithm']}{p} {job['budget']:g}s seed {job['seed']}: "
            f"relMSE {m['rel_mse']:.4g}, spots {m['bright_spots']}, bias {m['bias']:+.3%}, "
            f"FLIP {m['flip']:.4f}, wall {out.wall:.2f}s cpu {out.cpu:.2f}s")
    doc["finished"] = datetime.datetime.now().isoformat(timespec="seconds")
    doc["wall_seconds"] = time.perf_counter() - t_start
    doc["load_after"] = list(os.getloadavg())
    _write(results, _round(doc))
    return doc
