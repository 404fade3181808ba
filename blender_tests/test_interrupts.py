"""Stopping at every moment: Ctrl-C through render.py's start-up and render, and Esc during
the engine's export. Each runs in a subprocess, so that a crash is a failed test, not a
lost test session."""
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from tempera.image_io import read_exr

ROOT = Path(__file__).resolve().parents[1]
CORNELL = ROOT / "scenes" / "cornell_area.blend"


def cpu_seconds(pid):
    """User + system CPU time of a process: a clock that a loaded machine does not skew."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def interrupt_after(cpu, *args):
    """render.py, interrupted once it has used `cpu` seconds of CPU time."""
    p = subprocess.Popen([sys.executable, str(ROOT / "render.py"), str(CORNELL), *map(str, args)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while p.poll() is None and cpu_seconds(p.pid) < cpu:
        time.sleep(0.002)
    p.send_signal(signal.SIGINT)
    interrupted = time.perf_counter()
    out, err = p.communicate(timeout=300)
    return p.returncode, out, err, time.perf_counter() - interrupted


# In CPU seconds (wall time depends on the machine's load): Python's start-up takes ~0.01,
# render.py's imports ~0.2, `import bpy` ~0.8 and the .blend's load ~0.1 more, then the
# render. Before the fix, an interrupt inside the bpy import ended in SIGSEGV and one in the
# load was swallowed by a bpy handler (the render then ran its whole budget).
@pytest.mark.parametrize("cpu", [0.05, 0.3, 0.6, 0.85, 1.0, 2.0])
def test_ctrl_c_at_any_moment_of_render_py_stops_cleanly(cpu, tmp_path):
    exr = tmp_path / "partial.exr"
    status, out, err, after = interrupt_after(cpu, "--time", 30, "--quiet", "--output", exr)
    assert after < 25, "the interrupt was swallowed"
    assert status == 130, (status, err[-2000:])
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-2000:]
    assert "interrupted" in err.strip().splitlines()[-1]
    assert exr.exists() or cpu < 2.0, "2 CPU seconds in, the render has begun"
    if exr.exists():  # the render had begun: the partial image, finite and not black
        pixels = read_exr(str(exr))[0]
        assert np.isfinite(pixels).all() and pixels[..., :3].mean() > 0.05
        assert "writing the partial image" in err


ESC_DURING_EXPORT = """
import sys
sys.path.insert(0, {root!r})
import bpy, addon
from addon.engine import TemperaRenderEngine
addon.register()
bpy.ops.wm.open_mainfile(filepath={scene!r}, load_ui=False)
scene = bpy.context.scene
scene.render.engine = "TEMPERA"
scene.render.resolution_percentage = 25
scene.render.filepath = {out!r}
scene.render.use_file_extension = False
scene.render.image_settings.file_format = "OPEN_EXR"
TemperaRenderEngine._test_break = lambda self: True   # Esc, before the first object
bpy.ops.render.render(write_still=True)
print("render returned")
"""


def test_esc_during_the_export_with_write_still_does_not_crash_blender(tmp_path):
    """Blender writes the frame after render() returns: before the fix render() handed it
    no result on a cancelled export, and Blender crashed writing it (3 of 3 runs)."""
    out = tmp_path / "cancelled.exr"
    script = ESC_DURING_EXPORT.format(root=str(ROOT), scene=str(CORNELL), out=str(out))
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    assert "render returned" in p.stdout
    assert "stopped during the export" in p.stdout + p.stderr   # the user is told
    pixels = read_exr(str(out))[0]
    assert np.isfinite(pixels).all()
