"""render.py on a Dask cluster (--workers, --scheduler, --frames), and a worker thread that
fails mid-render, each run as a user runs it: a subprocess."""
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from tempera.image_io import read_exr

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "cornell_area.blend"


def run(*args, code=None):
    command = [sys.executable, str(ROOT / "render.py")] if code is None else [sys.executable, "-c", code]
    return subprocess.run([*command, *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)


def test_two_local_workers_write_the_two_thread_image(tmp_path):
    """Shares of 1 thread on 2 worker processes are workers 0 and 1 of one render: the EXR
    is the one 2 threads in one process write, bit for bit."""
    cluster, local = tmp_path / "cluster.exr", tmp_path / "local.exr"
    p = run(SCENE, "--spp", 4, "--seed", 3, "--workers", 2, "--threads", 1, "--output", cluster)
    assert p.returncode == 0, p.stderr
    q = run(SCENE, "--spp", 4, "--seed", 3, "--threads", 2, "--quiet", "--output", local)
    assert q.returncode == 0, q.stderr
    a, _, meta = read_exr(str(cluster))
    b, _, _ = read_exr(str(local))
    assert meta["tempera:cluster_shares"] == 2 and meta["tempera:threads"] == 2
    assert meta["tempera:spp"] == 4.0
    assert np.array_equal(a, b)


def test_unreachable_scheduler_is_one_line(tmp_path):
    p = run(SCENE, "--spp", 1, "--scheduler", "tcp://127.0.0.1:9", "--output", tmp_path / "x.exr")
    assert p.returncode == 1
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("render.py: error: ") and "cannot reach the Dask scheduler" in last
    assert "Traceback" not in p.stderr and not (tmp_path / "x.exr").exists()


def test_frames_are_named_as_blender_names_them(tmp_path):
    p = run(SCENE, "--spp", 1, "--frames", "2..3", "--workers", 2, "--quiet",
            "--output", tmp_path / "f_###.exr", "--output", tmp_path / "plain.png")
    assert p.returncode == 0, p.stderr
    names = sorted(f.name for f in tmp_path.iterdir())
    assert names == ["f_002.exr", "f_003.exr", "plain0002.png", "plain0003.png"], names
    two, _, meta = read_exr(str(tmp_path / "f_002.exr"))
    assert meta["tempera:frame"] == 2 and np.isfinite(two).all() and two[..., :3].mean() > 0
    assert read_exr(str(tmp_path / "f_003.exr"))[2]["tempera:frame"] == 3
    # In one process (the worker's threads, one per core there) the frame is the same image.
    q = run(SCENE, "--spp", 1, "--frames", "2", "--quiet", "--threads", meta["tempera:threads"],
            "--output", tmp_path / "one.exr")
    assert q.returncode == 0, q.stderr
    assert np.array_equal(read_exr(str(tmp_path / "one0002.exr"))[0], two)


def test_a_worker_thread_failing_mid_render_keeps_the_partial_image(tmp_path):
    """One worker thread raises after a few wavefront steps: render.py stops the others,
    writes the partial image, and ends with the reason (issue 9). Before, its wait loop
    re-raised forever and the process hung."""
    out = tmp_path / "partial.exr"
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT)!r})
        sys.argv = ["render.py", {str(SCENE)!r}, "--time", "60", "--threads", "2",
                    "--output", {str(out)!r}]
        import tempera.renderer as r
        drive = r.Renderer._drive
        calls = {{"n": 0}}

        class Failing:
            def __init__(self, embree):
                self.embree = embree
            def run(self, *args, **kwargs):
                calls["n"] += 1
                if calls["n"] > 40:
                    raise RuntimeError("injected worker failure")
                return self.embree.run(*args, **kwargs)

        def failing_drive(self, worker, lock):
            if worker is self.workers[0]:
                self.scene.embree = Failing(self.scene.embree)
            return drive(self, worker, lock)

        r.Renderer._drive = failing_drive
        import render
        render.main()
    """)
    p = run(code=code)
    assert p.returncode == 1, p.stderr
    assert "the render failed; writing the partial image" in p.stderr
    assert "injected worker failure" in p.stderr.strip().splitlines()[-1]
    pixels, _, meta = read_exr(str(out))
    assert np.isfinite(pixels).all() and pixels[..., :3].mean() > 0
    assert meta["tempera:elapsed"] < 60
