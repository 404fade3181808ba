"""Shared set-up for tests that run inside the pip `bpy` module."""
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# An installed tempera (with its native core) wins; its pure-Python parts suffice otherwise.
sys.path.append(str(ROOT / "native"))

import bpy  # noqa: E402

from addon.export import export_scene  # noqa: E402


class ExportProbe(bpy.types.RenderEngine):
    """A render engine that only exports: it hands tests the depsgraph a real render gets."""
    bl_idname = "TEMPERA_EXPORT_PROBE"
    bl_label = "Tempera export probe"
    kwargs = {}
    outcome = None

    def render(self, depsgraph):
        # Blender only logs exceptions raised in render(), so carry them out by hand.
        try:
            ExportProbe.outcome = export_scene(depsgraph, frame_set=self.frame_set, **ExportProbe.kwargs)
        except Exception as error:  # noqa: BLE001
            ExportProbe.outcome = error


bpy.utils.register_class(ExportProbe)


def follow_tempera(scene):
    """Cycles settings that Tempera renders as they are (no clamping, no glossy filter, no
    per-type bounce limit below max_bounces), so that tests see only the warnings they
    provoke (addon/export/render_settings.py warns for these)."""
    cycles = scene.cycles
    cycles.sample_clamp_direct = cycles.sample_clamp_indirect = cycles.blur_glossy = 0.0
    for name in ("diffuse_bounces", "glossy_bounces", "transmission_bounces",
                 "transparent_max_bounces"):
        setattr(cycles, name, cycles.max_bounces)


@pytest.fixture
def scene():
    """An empty scene, reset for every test."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    follow_tempera(bpy.context.scene)
    return bpy.context.scene


@pytest.fixture
def export(scene):
    """export(**kwargs) → SceneData from a render depsgraph (the scene needs a camera)."""
    def run(**kwargs):
        ExportProbe.kwargs, ExportProbe.outcome = kwargs, None
        scene.render.engine = ExportProbe.bl_idname
        bpy.ops.render.render()
        outcome = ExportProbe.outcome
        if isinstance(outcome, BaseException):
            raise outcome
        assert outcome is not None, "the probe engine did not run"
        return outcome
    return run
