"""PNG writing shared by the image writers (ROI crops, overlay, the workbench snapshot)."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import cv2
import numpy as np


def write_png(path: Union[str, Path], rgb: np.ndarray) -> Path:
    """An (H, W, 3) uint8 RGB image as PNG (OpenCV writes BGR)."""
    cv2.imwrite(str(path), cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2BGR))
    return Path(path)
