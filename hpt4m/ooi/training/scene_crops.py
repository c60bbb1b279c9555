"""Scene crops for training: boxes cut around the objects (and background) of rendered clutter scenes, padded,
shrunk and greyed the way the slice search's ROIs are."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ...errors import ConfigError
from ...types import OWNER_NONE
from ..classify import BACKGROUND, MASK_GREY, MIN_CROP_PX
from .augment import camera_effects
from .clutter import SCENE_FOV, SCENE_IMAGE, random_table_scene, render_scene_image
from .crops import LabelledCrops, object_classes


SCENE_MIN_OBJECT_PX = 40  # an object showing fewer pixels gives no crop (hidden or tiny)
SCENE_MIN_KEPT = 0.3  # a shrunk box must keep this share of its object's visible pixels to be labelled with it


def padded_box(box, rng: np.random.Generator, shape, *, pad=(-0.3, 0.6), jitter: float = 0.15) -> tuple[int, int, int, int]:
    """(u0, v0, u1, v1) of `box` grown by a random -30..60 % of its size and shifted up to `jitter` of it, clipped.

    Padded boxes take in the neighbours, as loose slices do; shrunk ones cut the object, as a tight (20 %)
    slice's hot core often does."""
    u0, v0, u1, v1 = box
    w, h = u1 - u0, v1 - v0
    p = rng.uniform(*pad)
    cu = (u0 + u1) / 2 + rng.uniform(-jitter, jitter) * w
    cv = (v0 + v1) / 2 + rng.uniform(-jitter, jitter) * h
    hw = max(w * (1 + p) / 2, MIN_CROP_PX)
    hh = max(h * (1 + p) / 2, MIN_CROP_PX)
    H, W = shape[:2]
    return (int(max(cu - hw, 0)), int(max(cv - hh, 0)), int(min(np.ceil(cu + hw), W)), int(min(np.ceil(cv + hh), H)))


def grey_outside_object(crop: NDArray[np.uint8], obj: NDArray[np.bool_], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Grey (MASK_GREY) outside the object's pixels dilated by a random amount, sometimes joined by a blob
    round it: the runtime mask is the hot cluster, which covers the object and spills onto its surroundings."""
    h, w = obj.shape
    r = int(rng.uniform(0, 0.25) * max(h, w))
    m = obj.astype(np.uint8)
    if r > 0:
        m = cv2.dilate(m, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)))
    if rng.uniform() < 0.4:
        vs, us = np.nonzero(obj)
        centre = (int(us.mean()), int(vs.mean()))
        axes = (int(rng.uniform(0.3, 0.6) * w), int(rng.uniform(0.3, 0.6) * h))
        cv2.ellipse(m, centre, axes, rng.uniform(0, 180), 0, 360, 1, -1)
    out = crop.copy()
    out[m == 0] = MASK_GREY
    return out


@dataclass
class SceneCrop:
    """A crop cut from a rendered scene image, with where it came from."""

    image: NDArray[np.uint8]  # (h, w, 3) uint8 RGB
    cls: str  # the object's class, or background
    box: tuple[int, int, int, int]  # (u0, v0, u1, v1) in the scene image
    index: int = -1  # the object's index in scene.objects; -1 for background


def object_crops(color: NDArray[np.uint8], owner: NDArray[np.int32], scene, rng: np.random.Generator, *,
                 mask_share: float = 0.5) -> list[SceneCrop]:
    """A crop of each object showing at least SCENE_MIN_OBJECT_PX pixels: its visible box, padded and jittered
    (neighbours intrude as they do in ROI boxes), greyed outside a dilated object mask in `mask_share` of them."""
    out = []
    for i, o in enumerate(scene.objects):
        vs, us = np.nonzero(owner == i)
        if len(vs) < SCENE_MIN_OBJECT_PX:
            continue
        u0, v0, u1, v1 = padded_box((us.min(), vs.min(), us.max() + 1, vs.max() + 1), rng, color.shape)
        kept = ((us >= u0) & (us < u1) & (vs >= v0) & (vs < v1)).mean()
        if min(u1 - u0, v1 - v0) < MIN_CROP_PX or kept < SCENE_MIN_KEPT:
            continue
        crop = color[v0:v1, u0:u1]
        if rng.uniform() < mask_share:
            crop = grey_outside_object(crop, owner[v0:v1, u0:u1] == i, rng)
        out.append(SceneCrop(np.ascontiguousarray(crop), o.cls, (u0, v0, u1, v1), i))
    return out


def background_crop(color: NDArray[np.uint8], owner: NDArray[np.int32], rng: np.random.Generator, *,
                    tries: int = 20, max_object_share: float = 0.1) -> Optional[SceneCrop]:
    """A box on the table, floor or wall holding no object's centre and few object pixels; None if none found."""
    H, W = owner.shape
    ids = [i for i in np.unique(owner) if i >= 0]
    centres = [np.argwhere(owner == i).mean(0) for i in ids]  # (v, u)
    anchors = np.argwhere(owner == OWNER_NONE)  # room and table pixels
    for _ in range(tries):
        side = rng.uniform(24, 160)
        w, h = int(side * rng.uniform(0.75, 1.33)), int(side)
        v, u = anchors[int(rng.integers(len(anchors)))] if len(anchors) else (rng.integers(H), rng.integers(W))
        u0, v0 = int(np.clip(u - w // 2, 0, max(W - w, 0))), int(np.clip(v - h // 2, 0, max(H - h, 0)))
        u1, v1 = min(u0 + w, W), min(v0 + h, H)
        if any(v0 <= c[0] < v1 and u0 <= c[1] < u1 for c in centres):
            continue
        if (owner[v0:v1, u0:u1] >= 0).mean() > max_object_share:
            continue
        return SceneCrop(color[v0:v1, u0:u1].copy(), BACKGROUND, (u0, v0, u1, v1))
    return None


def scene_crops(n_per_class: int, *, seed: int = 0, classes: Optional[list[str]] = None, camera_share: float = 0.3,
                log=None) -> LabelledCrops:
    """n_per_class crops of each object class and of `background`, cut from camera images of random table-top
    clutter rendered by the simulator (hpt4m.sim World/RenderCamera + sensor model), as the slice search cuts its ROIs.

    Each scene: a random table (size, colour, yaw) in a room of random colours, 2-6 objects 12-35 cm apart at
    random yaws, 1-3 random lights, ambient 0.2-0.5, a camera 0.7-3.5 m away at 10-60 deg elevation and any
    azimuth, colour noise and auto-exposure. Object classes are drawn favouring the ones still short of
    n_per_class; crops beyond n_per_class are dropped. camera_share: crops also put through `camera_effects`.
    """
    if not isinstance(n_per_class, (int, np.integer)) or n_per_class < 0:
        raise ConfigError(f"scene crops per class must be an integer >= 0, got {n_per_class!r}")
    objs = list(classes) if classes is not None else object_classes()
    unknown = [c for c in objs if c not in object_classes()]
    if unknown or not objs:
        raise ConfigError(f"scene crops: classes must be simulator object classes ({', '.join(object_classes())}), "
                          f"got {objs!r}")
    all_classes = objs + [BACKGROUND]
    rng = np.random.default_rng(seed)
    got: dict[str, list] = {c: [] for c in all_classes}
    n_scenes = 0
    while any(len(v) < n_per_class for v in got.values()):
        short = [c for c in objs if len(got[c]) < n_per_class] or objs
        scene = random_table_scene(rng, short)
        color, owner = render_scene_image(scene, rng)
        n_scenes += 1
        crops = object_crops(color, owner, scene, rng)
        bg = background_crop(color, owner, rng)
        if bg is not None:
            crops.append(bg)
        for sc in crops:
            if len(got[sc.cls]) < n_per_class:
                got[sc.cls].append(camera_effects(sc.image, rng) if rng.uniform() < camera_share else sc.image)
        if log is not None and n_scenes % 100 == 0:
            log(f"scene crops: {n_scenes} scenes, {sum(map(len, got.values()))} crops")
        if n_scenes > 50 * max(n_per_class, 1) * len(all_classes):  # a scene gives ~4 crops; this means a bug
            raise RuntimeError(f"scene crops: {n_scenes} scenes gave only {({c: len(v) for c, v in got.items()})}")
    images, labels = [], []
    for k in range(n_per_class):  # interleaved like synthetic_crops
        for i, c in enumerate(all_classes):
            images.append(got[c][k])
            labels.append(i)
    desc = {"scene": {
        "per_class": int(n_per_class), "seed": int(seed), "scenes": n_scenes,
        "renderer": "hpt4m.sim.render World/RenderCamera (RaycastingScene) + hpt4m.sim.sensor colour noise and auto-exposure",
        "randomised": "table size/colour/yaw, room colours, 2-6 objects 12-35 cm apart (random classes and yaws), "
                      "1-3 lights and ambient, camera 0.7-3.5 m at 10-60 deg elevation and any azimuth, box padding "
                      "-30..60 % and jitter (neighbours intrude), half greyed outside a dilated object mask, "
                      "camera effects",
        "image_px": list(SCENE_IMAGE), "fov_deg": list(SCENE_FOV),
    }}
    return LabelledCrops(images, np.array(labels, np.int64), all_classes, desc)
