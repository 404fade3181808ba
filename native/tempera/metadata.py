"""The settings and statistics a render records with its image: render.py writes them into
its EXRs, the engine into the RenderResult's stamp data (so F12 / `-f` EXRs carry them)."""
from __future__ import annotations


def render_metadata(renderer, stats: dict, scene_name: str, export_seconds: float) -> dict:
    metadata = {"tempera:" + k: v for k, v in renderer.settings_dict().items() if v is not None}
    metadata.update({"tempera:" + k: v for k, v in stats.items()})
    metadata["tempera:scene"] = scene_name
    metadata["tempera:export_seconds"] = export_seconds
    metadata["Software"] = "Tempera"
    return metadata
