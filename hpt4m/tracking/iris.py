"""Adaptive "iris" colour thresholds: the colour ranges follow auto-exposure (thesis 5.4).

When the camera's exposure gain rises, bright colours clip and shift: the orange helmet drifts
towards yellow and the yellow balls lose saturation; when it falls, everything darkens. After each
accepted pose the median HSV of the found balls and of the helmet is blended into running
statistics, and the ranges are rebuilt from them: the orange/yellow hue boundary sits midway
between the learned helmet and ball hues, and the saturation/value floors scale with what the
balls actually show.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray


@dataclass
class ColorStats:
    """Running median colour of one marker (OpenCV HSV)."""

    hsv: Optional[NDArray[np.float64]] = None  # (3,) hue, saturation, value; None until first seen

    def blend(self, sample: NDArray, rate: float) -> None:
        sample = np.asarray(sample, dtype=np.float64)
        self.hsv = sample.copy() if self.hsv is None else (1 - rate) * self.hsv + rate * sample


@dataclass
class ColorRanges:
    """HSV [lo, hi] of the three marker colours for one frame."""

    orange: tuple[NDArray, NDArray]
    yellow: tuple[NDArray, NDArray]
    blue: tuple[NDArray, NDArray]


def _arr(v: Sequence[float]) -> NDArray[np.float64]:
    return np.asarray(v, dtype=np.float64).copy()


@dataclass
class Iris:
    """Learns marker colours over time and gives the current colour ranges."""

    base: ColorRanges
    rate: float = 0.25
    enabled: bool = True
    orange: ColorStats = field(default_factory=ColorStats)
    yellow: ColorStats = field(default_factory=ColorStats)
    blue: ColorStats = field(default_factory=ColorStats)

    @staticmethod
    def from_config(cfg) -> "Iris":
        base = ColorRanges(
            orange=(_arr(cfg.orange_hsv_min), _arr(cfg.orange_hsv_max)),
            yellow=(_arr(cfg.yellow_hsv_min), _arr(cfg.yellow_hsv_max)),
            blue=(_arr(cfg.blue_hsv_min), _arr(cfg.blue_hsv_max)),
        )
        return Iris(base=base, rate=cfg.iris_rate, enabled=cfg.iris)

    def reset(self) -> None:
        self.orange, self.yellow, self.blue = ColorStats(), ColorStats(), ColorStats()

    @property
    def learned(self) -> bool:
        return self.enabled and self.yellow.hsv is not None

    def learn(self, *, yellow: Optional[NDArray] = None, orange: Optional[NDArray] = None, blue: Optional[NDArray] = None) -> None:
        """Blend in the median HSV (3,) of the pixels of each marker found in an accepted frame."""
        if not self.enabled:
            return
        for stats, s in ((self.yellow, yellow), (self.orange, orange), (self.blue, blue)):
            if s is not None and np.all(np.isfinite(s)):
                stats.blend(s, self.rate)

    def ranges(self) -> ColorRanges:
        """Colour ranges for the next frame (the base ranges until something is learned)."""
        b = self.base
        if not self.learned:
            return b
        y = self.yellow.hsv
        ylo, yhi = b.yellow[0].copy(), b.yellow[1].copy()
        olo, ohi = b.orange[0].copy(), b.orange[1].copy()
        blo, bhi = b.blue[0].copy(), b.blue[1].copy()
        # brightness follows the exposure: floors at a fraction of what the balls show
        ylo[1] = np.clip(0.55 * y[1], 40, b.yellow[0][1])
        ylo[2] = np.clip(0.45 * y[2], 20, b.yellow[0][2])
        gain = np.clip(y[2] / 200.0, 0.25, 1.0)
        if self.orange.hsv is not None:
            o = self.orange.hsv
            # hue boundary between helmet and balls, midway between what each shows now
            split = 0.5 * (o[0] + y[0])
            if o[0] + 3 < split < y[0] - 3:
                ohi[0] = np.floor(split)
                ylo[0] = np.floor(split) + 1
                olo[0] = min(olo[0], max(0.0, o[0] - 10))
                yhi[0] = max(yhi[0], y[0] + 10)
            olo[1] = np.clip(0.55 * o[1], 40, b.orange[0][1])
            olo[2] = np.clip(0.45 * o[2], 20, b.orange[0][2])
        if self.blue.hsv is not None:
            bl = self.blue.hsv
            blo[1] = np.clip(0.55 * bl[1], 40, b.blue[0][1])
            blo[2] = np.clip(0.45 * bl[2], 12, b.blue[0][2])
        else:
            blo[2] = max(12.0, b.blue[0][2] * gain)
        return ColorRanges(orange=(olo, ohi), yellow=(ylo, yhi), blue=(blo, bhi))
