"""Scene schema, anatomy geometry and rig presets for veinbench.

`load_scene(name_or_path)` gives a validated `Scene`; `scene.geometry()` the analytic layers and
vein tubes with vectorised queries; `scene.tissues()` the materials per layer and vein.
"""
from .anatomy import LAYER_NAMES, Demographics, ForearmSite, Layers, LayerSpec, PlanarSite, Vein
from .errors import SceneError
from .geometry import SceneGeometry, VeinTube
from .presets import PRESET_DIR, available_presets, load_scene, save_scene
from .rig import BandpassFilter, Camera, CameraOptics, LedArray, LinearLayout, StereoPair
from .scene import Scene, SceneTissues
from .settings import KernelSettings, RenderSettings
from .texture import InkTexture, MelaninTexture

__all__ = [
    "LAYER_NAMES",
    "BandpassFilter",
    "Camera",
    "CameraOptics",
    "Demographics",
    "InkTexture",
    "ForearmSite",
    "LayerSpec",
    "Layers",
    "LedArray",
    "LinearLayout",
    "MelaninTexture",
    "PRESET_DIR",
    "PlanarSite",
    "KernelSettings",
    "RenderSettings",
    "Scene",
    "SceneError",
    "SceneGeometry",
    "SceneTissues",
    "StereoPair",
    "Vein",
    "VeinTube",
    "available_presets",
    "load_scene",
    "save_scene",
]
