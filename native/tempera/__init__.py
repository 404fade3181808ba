"""Tempera: replica-exchange Metropolis light transport, the native core's Python face.

Nothing in this package imports bpy: it takes plain arrays (SceneData) and returns images.
"""
from .scene_data import SceneData, Camera, Light, Material, Lobe, SceneError, World

__all__ = ["SceneData", "Camera", "Light", "Material", "Lobe", "SceneError", "World"]
