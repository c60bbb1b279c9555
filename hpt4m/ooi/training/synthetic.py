"""Synthetic object crops: one simulator object at a random view over a random background, through the camera.

They imitate the ROI crops the slice search cuts from the camera image: one object rendered by the simulator
(hpt4m.sim.render.render_object_crop) at a random viewpoint, distance, size and lighting, over a random
procedural background, then put through the camera (iris/exposure, white balance, noise, blur), partly occluded,
jittered in position and scale and sometimes greyed outside an ROI-like ellipse. The `background` class is the
same without an object.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Optional, Union

import cv2
import numpy as np
from numpy.typing import NDArray

from ..classify import BACKGROUND, MIN_CROP_PX
from .augment import camera_effects, jitter_crop, occlude, random_background, roi_mask_grey
from .crops import LabelledCrops, object_classes
from .photos import load_backdrops


@lru_cache(maxsize=None)
def object_extent(cls: str) -> float:
    """Bounding-box diagonal of an object class's mesh, metres."""
    from ...sim.meshes import object_parts

    pts = np.concatenate([np.asarray(p.mesh.vertices) for p in object_parts(cls)])
    return float(np.linalg.norm(pts.max(0) - pts.min(0)))


def backdrop_window(photos: list[NDArray[np.uint8]], rng: np.random.Generator, width: int, height: int) -> NDArray[np.uint8]:
    """A random window of a random photo, resized to (height, width, 3): a real room behind the object."""
    img = photos[int(rng.integers(len(photos)))]
    h, w = img.shape[:2]
    side = rng.uniform(0.15, 0.6) * min(h, w)  # an ROI of a VGA frame is a tenth to a half of it
    ch = int(np.clip(side, MIN_CROP_PX, h))
    cw = int(np.clip(side * width / height, MIN_CROP_PX, w))
    x0, y0 = int(rng.integers(0, w - cw + 1)), int(rng.integers(0, h - ch + 1))
    win = img[y0:y0 + ch, x0:x0 + cw]
    if rng.uniform() < 0.5:
        win = win[:, ::-1]
    return cv2.resize(np.ascontiguousarray(win), (width, height), interpolation=cv2.INTER_AREA)


def synthetic_crop(cls: str, rng: np.random.Generator, backdrops: Optional[list[NDArray[np.uint8]]] = None) -> NDArray[np.uint8]:
    """One randomised ROI-like crop (h, w, 3) uint8 RGB of class `cls` (an object class or `background`).

    backdrops: optional photos of rooms; half the crops then use a window of one as the background.
    """
    side = int(rng.integers(56, 144))  # ROI crops of objects 1-3 m from a VGA camera
    w, h = int(side * rng.uniform(0.8, 1.25)), side
    pad = 1.25  # render larger, then jitter-crop back
    W, H = int(w * pad), int(h * pad)
    if backdrops and rng.uniform() < 0.5:
        bg = backdrop_window(backdrops, rng, W, H)
    else:
        bg = random_background(rng, W, H)
    if cls == BACKGROUND:
        img = bg
    else:
        from ...sim.render import render_object_crop

        hfov = rng.uniform(20, 40)
        fill = rng.uniform(0.45, 0.95) / pad  # object diagonal as a fraction of the rendered width
        dist = object_extent(cls) / (2 * np.tan(np.radians(hfov) / 2) * fill)
        L = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.3, 1.5)])
        img = render_object_crop(
            cls, size=(W, H), distance=float(dist), azimuth_deg=float(rng.uniform(0, 360)),
            elevation_deg=float(rng.uniform(-5, 60)), hfov_deg=float(hfov), yaw_deg=float(rng.uniform(-30, 30)),
            light_dir=tuple(L), ambient=float(rng.uniform(0.2, 0.55)), diffuse=float(rng.uniform(0.45, 0.95)),
            background=bg,
        )
    img = jitter_crop(img, rng, scale=(1 / pad * 0.95, 1.0))
    img = camera_effects(img, rng)
    if rng.uniform() < 0.25:
        img = occlude(img, rng)
    if rng.uniform() < 0.25:
        img = roi_mask_grey(img, rng)
    return img


def synthetic_crops(n_per_class: int, *, seed: int = 0, classes: Optional[list[str]] = None,
                    backdrops_dir: Optional[Union[str, Path]] = None) -> LabelledCrops:
    """n_per_class randomised crops of every simulator object class and of `background`.

    backdrops_dir: optional folder (searched recursively) of room photos to use as backgrounds.
    """
    classes = list(classes) if classes is not None else object_classes() + [BACKGROUND]
    rng = np.random.default_rng(seed)
    backdrops, names = load_backdrops(backdrops_dir) if backdrops_dir is not None else (None, [])
    images, labels = [], []
    for k in range(n_per_class):
        for i, c in enumerate(classes):
            images.append(synthetic_crop(c, rng, backdrops))
            labels.append(i)
    desc = {"synthetic": {
        "per_class": int(n_per_class), "seed": int(seed), "renderer": "hpt4m.sim.render.render_object_crop",
        "randomised": "viewpoint, distance/size, object yaw, lighting, iris/exposure, white balance, noise, blur, "
                      "procedural background and clutter, partial occlusion, crop jitter, ROI-ellipse greying",
    }}
    if backdrops_dir is not None:
        desc["synthetic"]["backdrops"] = {"path": str(backdrops_dir), "photos": names, "share": 0.5}
    return LabelledCrops(images, np.array(labels, np.int64), classes, desc)
