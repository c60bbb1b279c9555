"""Sensor model of an ASUS Xtion / Kinect v1: depth noise, quantisation, range, colour noise, iris.

Every effect is switchable (hpt4m.sim.scene.SceneSensor) and seeded with the frame index, so a
frame renders the same however it is reached. The auto-exposure ("iris") is a gain that follows
the image's mean brightness with a first-order lag; its state is the gain history, kept by IrisModel.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

from .render import RenderOut
from .scene import Iris, SceneSensor


_BANKS: dict[tuple[int, int], NDArray[np.float32]] = {}


def gaussian_noise(shape: tuple[int, ...], seed: int, index: int) -> NDArray[np.float32]:
    """Standard normal noise of `shape` for frame `index`, deterministic in (seed, index).

    Drawn as a window at a seeded offset into a bank of twice the size generated once per seed,
    which is ~10x faster than fresh draws and looks independent from frame to frame.
    """
    n = int(np.prod(shape))
    bank = _BANKS.get((seed, n))
    if bank is None:
        bank = _BANKS[(seed, n)] = np.random.default_rng(seed).standard_normal(2 * n, dtype=np.float32)
        if len(_BANKS) > 8:
            _BANKS.pop(next(iter(_BANKS)))
    off = int(np.random.default_rng([seed, index]).integers(0, n))
    return bank[off: off + n].reshape(shape)


def sense_depth(out: RenderOut, sensor: SceneSensor, index: int) -> NDArray[np.float32]:
    """(H, W) float32 metres, 0 = no return, after noise, quantisation, range and misregistration."""
    d = out.depth.astype(np.float32, copy=True)
    valid = d > 0
    if sensor.depth_noise.enabled and sensor.depth_noise.sigma_at_1m > 0:
        d += gaussian_noise(d.shape, sensor.depth_noise.seed, index) * (np.float32(sensor.depth_noise.sigma_at_1m) * d * d)
    if sensor.quantisation.enabled:
        step = np.float32(sensor.quantisation.step)
        d = np.round(d / step) * step
    if sensor.range.enabled:
        r = sensor.range
        valid &= (d >= r.min_range) & (d <= r.max_range) & (out.cos_incidence >= np.cos(np.radians(r.grazing_deg)))
    d = np.where(valid, d, np.float32(0)).astype(np.float32)
    if sensor.misregistration.enabled:
        d = shift_image(d, *sensor.misregistration.shift_px)
    return d


def shift_image(img: NDArray, du: int, dv: int) -> NDArray:
    """img moved by (du, dv) pixels (right, down), zero-filled."""
    du, dv = int(du), int(dv)
    out = np.zeros_like(img)
    H, W = img.shape[:2]
    src = img[max(-dv, 0): H - max(dv, 0), max(-du, 0): W - max(du, 0)]
    out[max(dv, 0): max(dv, 0) + src.shape[0], max(du, 0): max(du, 0) + src.shape[1]] = src
    return out


def sense_color(out: RenderOut, sensor: SceneSensor, index: int, gain: float = 1.0) -> NDArray[np.uint8]:
    """(H, W, 3) uint8 RGB from linear radiance after exposure gain and colour noise."""
    img = out.radiance * np.float32(255.0 * gain)
    if sensor.color_noise.enabled and sensor.color_noise.sigma > 0:
        img += gaussian_noise(img.shape, sensor.color_noise.seed, index) * np.float32(sensor.color_noise.sigma)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


def metered_brightness(radiance: NDArray) -> float:
    """What the exposure control meters: mean radiance (a lit lamp counts up to 4x white)."""
    return float(np.minimum(radiance, 4.0).mean())


class IrisModel:
    """Exposure gain per frame: g_k = g_{k-1} + a (g*(k) - g_{k-1}), g* = target / brightness, a = 1 - exp(-dt/tau).

    brightness_of(i) meters frame i (a small render); gains are computed in order and cached, so
    seeking to frame i costs the frames before it once.
    """

    def __init__(self, cfg: Iris, fps: float, brightness_of: Callable[[int], float]):
        self.cfg, self.dt, self.brightness_of = cfg, 1.0 / fps, brightness_of
        self.gains: list[float] = []

    def _desired(self, i: int) -> float:
        b = max(self.brightness_of(i), 1e-3)
        return float(np.clip(self.cfg.target / b, self.cfg.min_gain, self.cfg.max_gain))

    def gain(self, i: int) -> float:
        if not self.cfg.enabled:
            return 1.0
        a = 1.0 - np.exp(-self.dt / self.cfg.time_constant)
        while len(self.gains) <= i:
            k = len(self.gains)
            g = self._desired(k) if k == 0 else self.gains[-1] + a * (self._desired(k) - self.gains[-1])
            self.gains.append(float(g))
        return self.gains[i]
