"""A contact sheet of a crop set: one PNG row per class, to look at what the model trains on."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import cv2
import numpy as np

from .crops import LabelledCrops


def contact_sheet(crops: LabelledCrops, path: Union[str, Path], *, per_class: int = 10, tile: int = 72) -> Path:
    """Write a PNG grid: one row per class (name on the left), up to per_class crops each."""
    label_w = 130
    rows = []
    for i, c in enumerate(crops.classes):
        idx = np.flatnonzero(crops.labels == i)[:per_class]
        row = np.full((tile, label_w + per_class * tile, 3), 255, np.uint8)
        cv2.putText(row, c, (4, tile // 2 + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        for j, k in enumerate(idx):
            from ..onnx_model import letterbox

            row[:, label_w + j * tile: label_w + (j + 1) * tile] = letterbox(crops.images[k], tile, tile)
        rows.append(row)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.cvtColor(np.vstack(rows), cv2.COLOR_RGB2BGR))
    return path
