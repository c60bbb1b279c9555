"""HPT4M: head pose trajectory tracking and temporal thermal maps of human attention from RGB-D frames.

The engine: numpy, OpenCV, Open3D and onnxruntime only; it never imports a UI library.
"""

import os as _os

# One BLAS thread: the pipeline runs its own threads (engine, UI, slice search, read-ahead) on 2 cores, and
# OpenBLAS's pool fighting them made one 640x480 ray rotation (N x 3 @ 3 x 3) take 121 ms instead of 5 on this
# loaded machine. Set before numpy loads OpenBLAS (app/__init__.py does the same for the CLI); a process that
# imported numpy first keeps its own setting, and OPENBLAS_NUM_THREADS set outside wins.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .config import Config, load_config
from .engine import Engine, FrameResult
from .errors import ConfigError, HPT4MError, ModelError, SourceError
from .types import Frame, GroundTruth, Intrinsics, ObjectTruth

__all__ = ["Config", "load_config", "Engine", "FrameResult", "ConfigError", "HPT4MError", "ModelError", "SourceError",
           "Frame", "GroundTruth", "Intrinsics", "ObjectTruth"]
__version__ = "0.1.0"
