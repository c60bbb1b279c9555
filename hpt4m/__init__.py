"""HPT4M: head pose trajectory tracking and temporal thermal maps of human attention from RGB-D frames.

The engine: numpy, OpenCV, Open3D and onnxruntime only; it never imports a UI library.
"""

from .config import Config, load_config
from .engine import Engine, FrameResult
from .errors import ConfigError, HPT4MError, ModelError, SourceError
from .types import Frame, GroundTruth, Intrinsics, ObjectTruth

__all__ = ["Config", "load_config", "Engine", "FrameResult", "ConfigError", "HPT4MError", "ModelError", "SourceError",
           "Frame", "GroundTruth", "Intrinsics", "ObjectTruth"]
__version__ = "0.1.0"
