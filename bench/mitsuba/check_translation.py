"""Checks the Mitsuba translation: converged Mitsuba means against the Cycles references.

    .venv/bin/python bench/mitsuba/check_translation.py [--spp 256] [--seeds 8] [SCENE ...]

For each scene: export (bench/mitsuba/export.py), render --seeds independent Mitsuba
images of --spp samples, and compare their mean with scenes/references/SCENE.exr: the
per-channel image-mean ratio with its standard error (from both estimates' noise: the
spread between Mitsuba's seeds, the reference's variance channels, and the correlation of
Mitsuba's splatted Gaussian filter), and the excess-error z of tempera.metrics.
Run bench/mitsuba/setup.sh first. Prints one line per scene; writes nothing else.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench" / "mitsuba"))
from tempera.image_io import read_exr  # noqa: E402
from tempera.metrics import compare, sum_variance  # noqa: E402

HERE = ROOT / "bench" / "mitsuba"
PYTHON = HERE / ".venv" / "bin" / "python"


def mitsuba(npz: Path, out: Path, *args) -> dict:
    """bench/mitsuba/render.py in Mitsuba's venv; its JSON line."""
    cmd = f'. "{HERE}/env.sh" && exec "{PYTHON}" "{HERE}/render.py" "{npz}" "{out}" ' + " ".join(map(str, args))
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"Mitsuba failed on {npz.name}:\n{r.stderr}")
    for line in r.stderr.splitlines():
        print("   ", line)
    return json.loads(r.stdout.strip().splitlines()[-1])


def gaussian_correlation(stddev: float) -> np.ndarray:
    """Pixel correlation of a splatted Gaussian filter: its autocorrelation, exp(-l^2 / 4s^2)
    per axis (the noise of a sample shared by two pixels as far apart as l)."""
    reach = int(np.ceil(4 * stddev))
    lags = np.arange(-reach, reach + 1)
    a = np.exp(-lags ** 2 / (4 * stddev ** 2))
    return np.outer(a, a)


def export(name: str, out: Path) -> None:
    subprocess.run([sys.executable, str(HERE / "export.py"), str(ROOT / "scenes" / f"{name}.blend"),
                    str(out)], check=True, capture_output=True)


def main() -> None:
    import translate
    p = argparse.ArgumentParser()
    p.add_argument("scenes", nargs="*")
    p.add_argument("--spp", type=int, default=256)
    p.add_argument("--seeds", type=int, default=8)
    args = p.parse_args()
    names = args.scenes or sorted(x.stem for x in (ROOT / "scenes" / "references").glob("*.exr"))
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            npz = Path(tmp) / f"{name}.npz"
            export(name, npz)
            images = []
            for seed in range(args.seeds):
                out = Path(tmp) / f"{name}_{seed}.npy"
                mitsuba(npz, out, "--spp", args.spp, "--seed", seed)
                images.append(np.load(out).astype(np.float64))
            images = np.array(images)
            mean, var = images.mean(axis=0), images.var(axis=0, ddof=1) / len(images)
            pixels, channels, _ = read_exr(str(ROOT / "scenes" / "references" / f"{name}.exr"))
            index = {c: i for i, c in enumerate(channels)}
            ref = pixels[..., [index[c] for c in "RGB"]].astype(np.float64)
            ref_var = pixels[..., [index[f"var.{c}"] for c in "RGB"]].astype(np.float64)
            header, _ = translate.load(npz)
            corr = gaussian_correlation(translate.window_stddev(header["filter_width"]))
            c = compare(mean, var, ref, ref_var, corr)
            se = np.sqrt(sum_variance(var, corr) + ref_var.sum(axis=(0, 1))) / ref[..., 0].size
            se_ratio = se / ref.mean(axis=(0, 1))
            print(f"{name}: mean ratio {np.round(c.mean_ratio, 4)} +- {np.round(se_ratio, 4)}, "
                  f"excess-error z {c.excess_error_z:.2f}, MSE/expected {c.mse_over_expected:.3f}",
                  flush=True)


if __name__ == "__main__":
    main()
