"""Classify photos (or a box in each) with the ONNX OOI model: the top classes and scores per image.

With the shipped model (which carries the backbone's ImageNet head, see hpt4m/ooi/imagenet_prior.py) each line
also shows what the trained head alone said and the top ImageNet classes, so a user can see why.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hpt4m.errors import ConfigError

HELP = "classify photos with the OOI model (top classes per image or box)"


def add_arguments(p) -> None:
    p.add_argument("images", nargs="+", metavar="IMAGE", help="JPEG/PNG photos")
    p.add_argument("--box", help="x0,y0,x1,y1: classify this pixel box of every image (x right, y down; x1, y1 exclusive)")
    p.add_argument("--model", default=None, help="ONNX model with its .yaml card next to it (default: the config's ooi.model)")
    p.add_argument("--top", type=int, default=3, help="how many classes to show (default 3)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")


def parse_box(text: str) -> tuple[int, int, int, int]:
    """"x0,y0,x1,y1" -> ints, x1 > x0 and y1 > y0; ConfigError says what is wrong."""
    parts = text.replace(" ", "").split(",")
    try:
        x0, y0, x1, y1 = (int(v) for v in parts)
    except ValueError:
        raise ConfigError(f"--box {text!r}: expected four integers x0,y0,x1,y1 (pixels), e.g. --box 100,50,300,260") from None
    if x1 <= x0 or y1 <= y0 or x0 < 0 or y0 < 0:
        raise ConfigError(f"--box {text!r}: needs 0 <= x0 < x1 and 0 <= y0 < y1")
    return x0, y0, x1, y1


def read_photo(path: str):
    """(H, W, 3) uint8 RGB; ConfigError names the file when it is missing or not an image."""
    import cv2

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{path}: no such image file")
    data = np.fromfile(str(p), dtype=np.uint8)
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    if bgr is None:
        raise ConfigError(f"{path}: not a readable image (corrupt, empty, or not JPEG/PNG)")
    return np.ascontiguousarray(bgr[:, :, ::-1])


def crop_box(img, box, path: str):
    x0, y0, x1, y1 = box
    h, w = img.shape[:2]
    if x1 > w or y1 > h:
        raise ConfigError(f"{path}: --box {x0},{y0},{x1},{y1} reaches outside the {w}x{h} px image")
    return img[y0:y1, x0:x1]


def _top(scores, names, n: int) -> list[list]:
    order = np.argsort(-scores)[:n]
    return [[names[i], round(float(scores[i]), 4)] for i in order]


def run(args) -> int:
    from hpt4m.ooi.classify import resolve_model_path
    from hpt4m.ooi.onnx_model import OnnxClassifier

    from .common import config_from_args

    cfg = config_from_args(args)  # a bad --config fails here, as for every verb
    box = parse_box(args.box) if args.box else None
    if args.top < 1:
        raise ConfigError(f"--top {args.top}: must be at least 1")
    model = Path(args.model) if args.model else resolve_model_path(cfg.ooi.model)
    clf = OnnxClassifier(model)
    imagenet = None
    if clf.has_imagenet_prior:
        from hpt4m.ooi.imagenet_prior import imagenet_names

        imagenet = imagenet_names()
    crops = []
    for path in args.images:  # read every image first: a bad one fails before any result is printed
        img = read_photo(path)
        crops.append(crop_box(img, box, path) if box else img)
    results = []
    for path, crop in zip(args.images, crops):
        out = clf.explain([crop])
        r = {"image": path, "box": list(box) if box else None, "size": [int(crop.shape[1]), int(crop.shape[0])],
             "top": _top(out["scores"][0], clf.classes, args.top)}
        if imagenet is not None:
            r["trained_head"] = _top(out["trained"][0], clf.classes, args.top)
            r["imagenet"] = _top(out["imagenet"][0], imagenet, args.top)
        results.append(r)
    if args.json:
        print(json.dumps({"model": str(model), "results": results}, indent=2))
        return 0
    for r in results:
        where = f" box {','.join(map(str, r['box']))}" if r["box"] else ""
        print(f"{r['image']}{where}: " + ", ".join(f"{c} {s:.2f}" for c, s in r["top"]))
        if "imagenet" in r:
            print("    trained head: " + ", ".join(f"{c} {s:.2f}" for c, s in r["trained_head"])
                  + "  |  ImageNet: " + ", ".join(f"{c} {s:.2f}" for c, s in r["imagenet"]))
    return 0
