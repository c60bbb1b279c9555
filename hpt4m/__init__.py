"""HPT4M: head pose trajectory tracking and temporal thermal maps of human attention from RGB-D frames.

The engine: numpy, OpenCV, Open3D and onnxruntime only; it never imports a UI library. Importing the package does
nothing: the names below load their modules on first use (so `hpt4m.config.load_config()` loads no Open3D), and no
environment variable or thread limit is set here. Programs set thread limits in their entry point (the CLI:
hpt4m_app.cli; one BLAS thread suits the pipeline, which runs its own threads).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .lazy import lazy_attributes

if TYPE_CHECKING:
    from .config import Config, load_config
    from .engine import Engine, ParamEffects
    from .errors import ConfigError, HPT4MError, ModelError, SourceError
    from .types import ROI, Frame, FrameResult, GroundTruth, Intrinsics, ObjectTruth, OOIResult

_WHERE = {"Config": "config", "load_config": "config", "Engine": "engine", "ParamEffects": "engine",
          "ConfigError": "errors", "HPT4MError": "errors", "ModelError": "errors", "SourceError": "errors",
          "ROI": "types", "Frame": "types", "FrameResult": "types", "GroundTruth": "types", "Intrinsics": "types",
          "ObjectTruth": "types", "OOIResult": "types"}

__all__ = ["Config", "load_config", "Engine", "ParamEffects", "FrameResult", "OOIResult", "ROI", "ConfigError", "HPT4MError", "ModelError", "SourceError",
           "Frame", "GroundTruth", "Intrinsics", "ObjectTruth"]
__version__ = "0.1.0"


__getattr__, __dir__ = lazy_attributes(__name__, _WHERE, globals())
