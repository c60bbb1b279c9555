"""Augmentation of training crops: procedural room backgrounds and the camera (exposure, noise, occlusion,
jitter), applied to simulator renders and user photos alike."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from ..classify import MASK_GREY, MIN_CROP_PX


def random_color(rng: np.random.Generator, *, saturated: bool = False) -> NDArray[np.float64]:
    """An RGB colour 0..255: mostly the greys, beiges and browns of rooms and tables."""
    hsv = np.array([[[rng.uniform(0, 180), rng.uniform(0, 255 if saturated else 90), rng.uniform(40, 240)]]], np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0].astype(np.float64)


def random_background(rng: np.random.Generator, width: int, height: int) -> NDArray[np.uint8]:
    """A (height, width, 3) uint8 RGB backdrop: flat, gradient, blotchy texture, an edge or stripes, plus clutter."""
    kind = rng.integers(5)
    c0, c1 = random_color(rng), random_color(rng)
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    if kind == 0:
        img = np.broadcast_to(c0, (height, width, 3)).copy()
    elif kind == 1:
        a = rng.uniform(0, 2 * np.pi)
        s = (np.cos(a) * xx / width + np.sin(a) * yy / height)
        s = (s - s.min()) / max(np.ptp(s), 1e-9)
        img = c0 + s[..., None] * (c1 - c0)
    elif kind == 2:
        g = rng.uniform(0, 1, (rng.integers(2, 8), rng.integers(2, 8)))
        s = cv2.resize(g, (width, height), interpolation=cv2.INTER_CUBIC).clip(0, 1)
        img = c0 + s[..., None] * (c1 - c0)
    elif kind == 3:  # a table edge or a wall corner
        a = rng.uniform(0, np.pi)
        d = np.cos(a) * (xx - width / 2) + np.sin(a) * (yy - height / 2) - rng.uniform(-0.4, 0.4) * width
        img = np.where((d > 0)[..., None], c0, c1)
    else:  # stripes (wood grain, blinds, shelves)
        period = rng.uniform(6, 30)
        a = rng.uniform(0, np.pi)
        s = 0.5 + 0.5 * np.sin((np.cos(a) * xx + np.sin(a) * yy) * 2 * np.pi / period)
        img = c0 + s[..., None] * (c1 - c0) * rng.uniform(0.2, 1.0)
    img = img + rng.normal(0, rng.uniform(0, 8), img.shape)
    out = np.clip(img, 0, 255).astype(np.uint8)
    for _ in range(rng.integers(0, 4)):  # clutter at the edges: other things in the room
        col = tuple(int(v) for v in random_color(rng, saturated=rng.uniform() < 0.3))
        cx, cy = int(rng.choice([rng.uniform(0, 0.2), rng.uniform(0.8, 1)]) * width), int(rng.uniform(0, 1) * height)
        w2, h2 = int(rng.uniform(0.05, 0.3) * width), int(rng.uniform(0.05, 0.3) * height)
        if rng.uniform() < 0.5:
            cv2.rectangle(out, (cx - w2, cy - h2), (cx + w2, cy + h2), col, -1)
        else:
            cv2.ellipse(out, (cx, cy), (max(1, w2), max(1, h2)), rng.uniform(0, 180), 0, 360, col, -1)
    return out


def camera_effects(img: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Auto-exposure/iris gain and gamma, white balance, sensor noise and defocus blur."""
    x = img.astype(np.float32) / 255.0
    x = x * rng.uniform(0.6, 1.5) * rng.uniform(0.9, 1.1, 3).astype(np.float32)
    x = np.clip(x, 0, 1) ** rng.uniform(0.8, 1.25)
    x = x * 255.0 + rng.normal(0, rng.uniform(0, 6), x.shape).astype(np.float32)
    out = np.clip(x, 0, 255).astype(np.uint8)
    if rng.uniform() < 0.3:
        out = cv2.GaussianBlur(out, (0, 0), rng.uniform(0.5, 1.3))
    return out


def occlude(img: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Cover 10-35 % of the crop from one side with a flat or textured occluder."""
    h, w = img.shape[:2]
    out = img.copy()
    frac = rng.uniform(0.1, 0.35)
    side = rng.integers(4)
    patch = random_background(rng, w, h)
    if side == 0:
        out[:, : int(frac * w)] = patch[:, : int(frac * w)]
    elif side == 1:
        out[:, w - int(frac * w):] = patch[:, w - int(frac * w):]
    elif side == 2:
        out[h - int(frac * h):] = patch[h - int(frac * h):]
    else:  # a corner block
        k = int(np.sqrt(frac) * min(h, w))
        out[:k, :k] = patch[:k, :k]
    return out


def roi_mask_grey(img: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Grey out everything outside a random ellipse round the centre, as a masked ROI crop looks."""
    h, w = img.shape[:2]
    m = np.zeros((h, w), np.uint8)
    centre = (int(w / 2 + rng.uniform(-0.1, 0.1) * w), int(h / 2 + rng.uniform(-0.1, 0.1) * h))
    axes = (int(rng.uniform(0.38, 0.6) * w), int(rng.uniform(0.38, 0.6) * h))
    cv2.ellipse(m, centre, axes, rng.uniform(0, 180), 0, 360, 255, -1)
    out = img.copy()
    out[m == 0] = MASK_GREY
    return out


def jitter_crop(img: NDArray[np.uint8], rng: np.random.Generator, *, scale=(0.75, 1.0)) -> NDArray[np.uint8]:
    """A random sub-window: 75-100 % of the size, aspect 3:4..4:3, shifted off centre."""
    h, w = img.shape[:2]
    s = rng.uniform(*scale)
    aspect = np.exp(rng.uniform(np.log(0.75), np.log(1.33)))
    cw = int(np.clip(w * s * np.sqrt(aspect), MIN_CROP_PX, w))
    ch = int(np.clip(h * s / np.sqrt(aspect), MIN_CROP_PX, h))
    x0, y0 = int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1))
    return img[y0:y0 + ch, x0:x0 + cw].copy()


def augment_photo(img: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Another view of a user photo: crop jitter, mirror, exposure and noise."""
    out = jitter_crop(img, rng, scale=(0.7, 1.0))
    if rng.uniform() < 0.5:
        out = out[:, ::-1].copy()
    return camera_effects(out, rng)
