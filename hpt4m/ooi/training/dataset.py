"""Training crops for the OOI classifier: simulator renders of every object class, and user photo folders.

Synthetic crops imitate the ROI crops the slice search cuts from the camera image: one object
rendered by the simulator (hpt4m.sim.render.render_object_crop) at a random viewpoint, distance,
size and lighting, over a random procedural background, then put through the camera (iris/exposure,
white balance, noise, blur), partly occluded, jittered in position and scale and sometimes greyed
outside an ROI-like ellipse. The `background` class is the same without an object. A user folder
`DIR/CLASS/*.jpg|png` adds photos, the way the thesis retrained its model on its lab objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Optional, Union

import cv2
import numpy as np
from numpy.typing import NDArray

from ...errors import ConfigError
from ...types import OWNER_NONE
from ..classify import BACKGROUND, MASK_GREY, MIN_CROP_PX

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
MAX_PHOTO_PX = 320  # user photos are shrunk to this longer side on load (memory; the net sees 224 px)


def object_classes() -> list[str]:
    """The simulator's object classes, in its order."""
    from ...sim.scene import OBJECT_CLASSES

    return list(OBJECT_CLASSES)


@dataclass
class LabelledCrops:
    """RGB crops with class labels."""

    images: list[NDArray[np.uint8]]  # each (h, w, 3) uint8 RGB, sizes vary
    labels: NDArray[np.int64]  # (N,) index into classes
    classes: list[str]
    description: dict = field(default_factory=dict)  # what they are, for the model card

    def __len__(self) -> int:
        return len(self.images)

    def counts(self) -> dict[str, int]:
        return {c: int((self.labels == i).sum()) for i, c in enumerate(self.classes)}

    def subset(self, idx) -> "LabelledCrops":
        idx = np.asarray(idx, dtype=np.int64)
        return LabelledCrops([self.images[i] for i in idx], self.labels[idx], list(self.classes), dict(self.description))


def merge(a: LabelledCrops, b: LabelledCrops) -> LabelledCrops:
    """One set with the union of the classes (a's order first)."""
    classes = list(a.classes) + [c for c in b.classes if c not in a.classes]
    remap = np.array([classes.index(c) for c in b.classes], dtype=np.int64)
    labels = np.concatenate([a.labels, remap[b.labels] if len(b) else np.zeros(0, np.int64)])
    return LabelledCrops(a.images + b.images, labels, classes, {**a.description, **b.description})


def stratified_split(labels: NDArray[np.int64], fraction: float, *, seed: int) -> tuple[NDArray, NDArray]:
    """(train, held-out) index arrays; each class gives round(fraction * n) (at least 1 when n >= 2)."""
    rng = np.random.default_rng(seed)
    train, test = [], []
    for c in np.unique(labels):
        idx = rng.permutation(np.flatnonzero(labels == c))
        k = int(round(fraction * len(idx)))
        k = max(1, k) if len(idx) >= 2 else 0
        test.extend(idx[:k])
        train.extend(idx[k:])
    return np.sort(np.array(train, np.int64)), np.sort(np.array(test, np.int64))


# ---------------------------------------------------------------- procedural backgrounds


def _rand_colour(rng: np.random.Generator, *, saturated: bool = False) -> NDArray[np.float64]:
    """An RGB colour 0..255: mostly the greys, beiges and browns of rooms and tables."""
    hsv = np.array([[[rng.uniform(0, 180), rng.uniform(0, 255 if saturated else 90), rng.uniform(40, 240)]]], np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0].astype(np.float64)


def random_background(rng: np.random.Generator, width: int, height: int) -> NDArray[np.uint8]:
    """A (height, width, 3) uint8 RGB backdrop: flat, gradient, blotchy texture, an edge or stripes, plus clutter."""
    kind = rng.integers(5)
    c0, c1 = _rand_colour(rng), _rand_colour(rng)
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
        col = tuple(int(v) for v in _rand_colour(rng, saturated=rng.uniform() < 0.3))
        cx, cy = int(rng.choice([rng.uniform(0, 0.2), rng.uniform(0.8, 1)]) * width), int(rng.uniform(0, 1) * height)
        w2, h2 = int(rng.uniform(0.05, 0.3) * width), int(rng.uniform(0.05, 0.3) * height)
        if rng.uniform() < 0.5:
            cv2.rectangle(out, (cx - w2, cy - h2), (cx + w2, cy + h2), col, -1)
        else:
            cv2.ellipse(out, (cx, cy), (max(1, w2), max(1, h2)), rng.uniform(0, 180), 0, 360, col, -1)
    return out


# ---------------------------------------------------------------- the camera: exposure, noise, occlusion, jitter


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


# ---------------------------------------------------------------- synthetic crops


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


# ---------------------------------------------------------------- user folders


def read_image(path: Union[str, Path], *, max_px: int = MAX_PHOTO_PX) -> NDArray[np.uint8]:
    """(h, w, 3) uint8 RGB of an image file; ConfigError names the file when it cannot be read."""
    path = Path(path)
    try:
        data = np.fromfile(str(path), dtype=np.uint8)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read image file: {e.strerror}") from None
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise ConfigError(f"{path}: not a readable image (corrupt or not JPEG/PNG); fix or remove it")
    if min(bgr.shape[:2]) < MIN_CROP_PX:
        raise ConfigError(f"{path}: image is {bgr.shape[1]}x{bgr.shape[0]} px, too small (need {MIN_CROP_PX} px a side)")
    s = max_px / max(bgr.shape[:2])
    if s < 1.0:
        bgr = cv2.resize(bgr, (round(bgr.shape[1] * s), round(bgr.shape[0] * s)), interpolation=cv2.INTER_AREA)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def load_folder(root: Union[str, Path]) -> LabelledCrops:
    """Photos from `root/CLASS/*.jpg|jpeg|png`; the sub-folder names are the classes (sorted).

    Raises ConfigError naming the folder or file: a missing root, no class folders, a class folder
    with no images, an unreadable image.
    """
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: training folder not found; expected {root}/CLASS/*.jpg|png")
    class_dirs = sorted(d for d in root.iterdir() if d.is_dir() and not d.name.startswith("."))
    if not class_dirs:
        raise ConfigError(f"{root}: no class folders; expected {root}/CLASS/*.jpg|png, one folder per class")
    images, labels, classes = [], [], []
    for d in class_dirs:
        files = sorted(f for f in d.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise ConfigError(f"{d}: class folder {d.name!r} has no .jpg/.jpeg/.png images; add some or remove the folder")
        classes.append(d.name)
        for f in files:
            images.append(read_image(f))
            labels.append(len(classes) - 1)
    desc = {"folder": {"path": str(root), "images": {c: int(sum(1 for l in labels if l == i)) for i, c in enumerate(classes)}}}
    return LabelledCrops(images, np.array(labels, np.int64), classes, desc)


def load_backdrops(root: Union[str, Path]) -> tuple[list[NDArray[np.uint8]], list[str]]:
    """Every .jpg/.jpeg/.png under `root` (recursively, following links) and their paths (relative, or a link's target).

    ConfigError when there is none or one is unreadable."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: backdrop folder not found")
    files = sorted(f for f in root.rglob("*") if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ConfigError(f"{root}: no .jpg/.jpeg/.png backdrop photos in it")
    names = [str(f.resolve()) if f.is_symlink() else str(f.relative_to(root)) for f in files]  # where a link's photo really is
    return [read_image(f, max_px=640) for f in files], names


def augment_photo(img: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
    """Another view of a user photo: crop jitter, mirror, exposure and noise."""
    out = jitter_crop(img, rng, scale=(0.7, 1.0))
    if rng.uniform() < 0.5:
        out = out[:, ::-1].copy()
    return camera_effects(out, rng)


# ---------------------------------------------------------------- looking at them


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


# ---------------------------------------------------------------- scene crops: random table-top clutter


SCENE_IMAGE = (640, 480)  # the scene camera's resolution and field of view (an Xtion, like the scenes)
SCENE_FOV = (58.0, 45.0)
SCENE_MIN_OBJECT_PX = 40  # an object showing fewer pixels gives no crop (hidden or tiny)
SCENE_MIN_KEPT = 0.3  # a shrunk box must keep this share of its object's visible pixels to be labelled with it


def random_table(rng: np.random.Generator, room_size) -> "Furniture":
    """A table of random size and colour in the middle of the room, at a random yaw."""
    from ...sim.scene import Furniture

    size = [float(rng.uniform(0.6, 1.6)), float(rng.uniform(0.5, 1.0)), float(rng.uniform(0.45, 0.95))]
    colour = [int(v) for v in _rand_colour(rng)]
    pos = [room_size[0] / 2, room_size[1] / 2, 0.0]
    return Furniture(name="table", kind="table", position=pos, yaw_deg=float(rng.uniform(0, 360)), size=size, color=colour)


def place_on_table(rng: np.random.Generator, table, classes: list[str], *, spacing=(0.12, 0.35)) -> list[tuple[float, float]]:
    """World (x, y) of each object: the first anywhere on the top, each next one `spacing` metres from a random
    earlier one and at least spacing[0] from all (clutter, not a grid); objects that find no room are left out."""
    from ...geometry import euler_to_R

    R = euler_to_R(np.radians(table.yaw_deg))[:2, :2]
    half = np.array(table.size[:2]) / 2 - 0.06  # keep bases on the top
    placed: list[np.ndarray] = []  # table-frame (x, y)
    for _ in classes:
        for _try in range(30):
            if not placed:
                p = rng.uniform(-half, half)
            else:
                a, r = rng.uniform(0, 2 * np.pi), rng.uniform(*spacing)
                p = placed[int(rng.integers(len(placed)))] + r * np.array([np.cos(a), np.sin(a)])
            if (np.abs(p) <= half).all() and all(np.linalg.norm(p - q) >= spacing[0] for q in placed):
                placed.append(p)
                break
    centre = np.array(table.position[:2])
    return [tuple(float(v) for v in centre + R @ p) for p in placed]


def random_camera(rng: np.random.Generator, target: np.ndarray, *, distance=(0.7, 3.5), elevation_deg=(10.0, 60.0)):
    """(position, look_at) of a camera `distance` from `target`, `elevation_deg` above it, at any azimuth,
    aimed near the target (so the objects fall anywhere in the frame, not only at its centre)."""
    d, e, a = rng.uniform(*distance), np.radians(rng.uniform(*elevation_deg)), rng.uniform(0, 2 * np.pi)
    pos = target + d * np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    look = target + rng.normal(0, 0.08 * d, 3)
    return pos, look


def random_table_scene(rng: np.random.Generator, classes: list[str], *, n_objects=(2, 6)):
    """A Scene: a room, a random table, 2-6 objects of `classes` (drawn by the caller) at random yaws, random
    lights and ambient, and a random camera looking at the table top; no subject."""
    from ...sim.scene import PointLight, Room, Scene, SceneCamera, SceneObject

    n = int(rng.integers(n_objects[0], n_objects[1] + 1))
    picked = [classes[int(i)] for i in rng.integers(len(classes), size=n)]
    room = Room(size=[9.0, 9.0, 3.0], floor_color=[int(v) for v in _rand_colour(rng)],
                wall_color=[int(v) for v in _rand_colour(rng)], ceiling_color=[220, 220, 220])
    table = random_table(rng, room.size)
    top = table.size[2]
    spots = place_on_table(rng, table, picked)
    objects = [SceneObject(name=f"o{i}", cls=c, position=[x, y, top], yaw_deg=float(rng.uniform(0, 360)))
               for i, (c, (x, y)) in enumerate(zip(picked, spots))]
    if objects:  # aim at the clutter
        target = np.array([np.mean([o.position[0] for o in objects]), np.mean([o.position[1] for o in objects]), top + 0.05])
    else:
        target = np.array([*table.position[:2], top])
    pos, look = random_camera(rng, target)
    room.size[2] = float(max(3.0, pos[2] + 0.4))  # high cameras stay under the ceiling
    cx, cy = room.size[0] / 2, room.size[1] / 2
    lights = [PointLight(position=[float(cx + rng.uniform(-2, 2)), float(cy + rng.uniform(-2, 2)), float(rng.uniform(1.8, 2.9))],
                         intensity=float(rng.uniform(0.15, 0.6))) for _ in range(int(rng.integers(1, 4)))]
    camera = SceneCamera(position=[float(v) for v in pos], look_at=[float(v) for v in look], width=SCENE_IMAGE[0],
                         height=SCENE_IMAGE[1], hfov_deg=SCENE_FOV[0], vfov_deg=SCENE_FOV[1])
    scene = Scene(name="table-clutter", camera=camera, room=room, furniture=[table], objects=objects,
                  ambient=float(rng.uniform(0.2, 0.5)), lights=lights)
    scene.subject.body.enabled = False
    return scene


def render_scene_image(scene, rng: np.random.Generator) -> tuple[NDArray[np.uint8], NDArray[np.int32]]:
    """(colour (H, W, 3) uint8 RGB, owner (H, W) int32 object index or < 0) of the scene camera, through the
    sensor model: colour noise of a random strength and the auto-exposure gain settled on this view."""
    from ...sim.render import RenderCamera, World, camera_pose
    from ...sim.sensor import metered_brightness, sense_color
    from ...types import Intrinsics

    c = scene.camera
    view = RenderCamera(World(scene), camera_pose(scene), Intrinsics.from_fov(c.width, c.height, c.hfov_deg, c.vfov_deg))
    out = view.render(None, [])
    iris = scene.sensor.iris
    gain = float(np.clip(rng.uniform(0.35, 0.5) / max(metered_brightness(out.radiance), 1e-3), iris.min_gain, iris.max_gain))
    scene.sensor.color_noise.sigma = float(rng.uniform(1.0, 6.0))
    color = sense_color(out, scene.sensor, int(rng.integers(1 << 30)), gain)
    return color, out.owner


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
