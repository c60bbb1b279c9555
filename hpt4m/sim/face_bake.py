"""One-time build step: bake a real face photo into the canonical face mesh's UV texture.

    python -m hpt4m.sim.face_bake PHOTO --models DIR --out static/sim/face/NAME.png

Runs MediaPipe's face detector and 468-point landmark model (`face_detection_short_range.tflite`,
`face_landmark.tflite`, from the mediapipe==0.10.21 wheel) on the photo through ai-edge-litert,
then warps every mesh triangle from its landmark triangle in the photo to its triangle in UV space
(piecewise affine). The PNG and a provenance JSON beside it are committed, so the simulator never
needs the models. FaceLandmarker is also what the tests use to check that renders show a face.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import DependencyError, ModelError
from .face_head import canonical_face_mesh

TEXTURE_SIZE = 512
DETECTOR_FILE = "face_detection_short_range.tflite"
FULL_RANGE_FILE = "face_detection_full_range_sparse.tflite"
LANDMARK_FILE = "face_landmark.tflite"


def _anchors_short() -> NDArray[np.float64]:
    """Anchor centres (896, 2) of the short-range detector: 16x16 x 2 and 8x8 x 6 (strides 8, 16, 16, 16)."""
    out = []
    for grid, per in ((16, 2), (8, 6)):
        c = (np.arange(grid) + 0.5) / grid
        yy, xx = np.meshgrid(c, c, indexing="ij")
        out.append(np.repeat(np.stack([xx.ravel(), yy.ravel()], 1), per, axis=0))
    return np.concatenate(out)


def _anchors_full() -> NDArray[np.float64]:
    c = (np.arange(48) + 0.5) / 48
    yy, xx = np.meshgrid(c, c, indexing="ij")
    return np.stack([xx.ravel(), yy.ravel()], 1)


@dataclass
class FaceDetection:
    score: float
    box: NDArray[np.float64]  # (4,) x0, y0, x1, y1 in image pixels
    keypoints: NDArray[np.float64]  # (6, 2) eyes (subject's right, left), nose, mouth, ears, image pixels


@dataclass
class FaceLandmarks:
    points: NDArray[np.float64]  # (468, 3) x, y image pixels, z in pixels (scaled like x and y)
    presence: float
    detection: FaceDetection


def _load(path: Path):
    try:
        from ai_edge_litert.interpreter import Interpreter
    except ImportError as e:  # only the build step and the render checks need it
        raise DependencyError("the face models need ai-edge-litert: pip install ai-edge-litert==2.3.0") from e
    if not path.is_file():
        raise ModelError(f"{path}: no such model file (extract it from the mediapipe==0.10.21 wheel)")
    it = Interpreter(model_path=str(path), num_threads=1)
    it.allocate_tensors()
    return it


class FaceLandmarker:
    """MediaPipe face detection (short- or full-range) + 468 landmarks on an RGB uint8 image."""

    def __init__(self, models_dir, *, full_range: bool = False):
        d = Path(models_dir)
        self.full_range = full_range
        self.det = _load(d / (FULL_RANGE_FILE if full_range else DETECTOR_FILE))
        self.lmk = _load(d / LANDMARK_FILE)
        self.det_size = 192 if full_range else 128
        self.anchors = _anchors_full() if full_range else _anchors_short()

    def _run(self, it, x: NDArray) -> list[NDArray]:
        it.set_tensor(it.get_input_details()[0]["index"], x[None].astype(np.float32))
        it.invoke()
        return [it.get_tensor(o["index"]) for o in it.get_output_details()]

    def detect(self, rgb: NDArray[np.uint8], min_score: float = 0.5) -> list[FaceDetection]:
        """Faces in the image, best first (letterboxed to the detector's square input, weighted NMS)."""
        H, W = rgb.shape[:2]
        S = self.det_size
        s = S / max(H, W)
        pad_x, pad_y = (S - W * s) / 2, (S - H * s) / 2
        M = np.array([[s, 0, pad_x], [0, s, pad_y]])
        x = cv2.warpAffine(rgb, M, (S, S), flags=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR).astype(np.float32) / 127.5 - 1
        reg, logit = self._run(self.det, x)
        reg, logit = reg[0].astype(np.float64), logit[0, :, 0].astype(np.float64)
        score = 1 / (1 + np.exp(-np.clip(logit, -100, 100)))
        keep = np.flatnonzero(score >= min_score)
        if len(keep) == 0:
            return []
        r = reg[keep] / S
        a = self.anchors[keep]
        cx, cy = r[:, 0] + a[:, 0], r[:, 1] + a[:, 1]
        boxes = np.stack([cx - r[:, 2] / 2, cy - r[:, 3] / 2, cx + r[:, 2] / 2, cy + r[:, 3] / 2], 1) * S
        kps = (r[:, 4:16].reshape(-1, 6, 2) + a[:, None, :]) * S
        to_img = lambda p: (p - np.array([pad_x, pad_y])) / s  # noqa: E731
        boxes = np.concatenate([to_img(boxes[:, :2]), to_img(boxes[:, 2:])], 1)
        kps = to_img(kps)
        return _weighted_nms(score[keep], boxes, kps)

    def landmarks(self, rgb: NDArray[np.uint8], det: FaceDetection, *, scale: float = 1.5) -> FaceLandmarks:
        """468 landmarks in the ROI from the detection's eye line (MediaPipe's rotated square, scale 1.5)."""
        re, le = det.keypoints[0], det.keypoints[1]
        angle = np.arctan2(le[1] - re[1], le[0] - re[0])
        centre = (det.box[:2] + det.box[2:]) / 2
        size = scale * max(det.box[2] - det.box[0], det.box[3] - det.box[1])
        return self._landmarks_roi(rgb, centre, size, angle, det)

    def refine(self, rgb: NDArray[np.uint8], lm: FaceLandmarks) -> FaceLandmarks:
        """Landmarks again in the ROI from the previous landmarks (MediaPipe's tracking re-crop)."""
        p = lm.points[:, :2]
        lo, hi = p.min(0), p.max(0)
        a, b = p[33], p[263]  # outer eye corners: subject's right, left
        angle = np.arctan2(b[1] - a[1], b[0] - a[0])
        return self._landmarks_roi(rgb, (lo + hi) / 2, 1.5 * max(hi - lo), angle, lm.detection)

    def _landmarks_roi(self, rgb, centre, size, angle, det) -> FaceLandmarks:
        c, s = np.cos(angle), np.sin(angle)
        k = size / 192
        # crop pixel (u, v) -> image: centre + R(angle) @ ((u, v) - 96) * k
        A = np.array([[c * k, -s * k], [s * k, c * k]])
        t = np.asarray(centre) - A @ np.array([96.0, 96.0])
        M_img_crop = np.hstack([A, t[:, None]])
        crop = cv2.warpAffine(rgb, M_img_crop, (192, 192), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT)
        raw, pres = self._run(self.lmk, crop.astype(np.float32) / 255.0)
        p = raw.reshape(468, 3).astype(np.float64)
        xy = p[:, :2] @ A.T + t
        z = p[:, 2] * k
        presence = float(1 / (1 + np.exp(-np.clip(float(pres.ravel()[0]), -100, 100))))
        return FaceLandmarks(np.column_stack([xy, z]), presence, det)


def _weighted_nms(score, boxes, kps, iou_thr: float = 0.3) -> list[FaceDetection]:
    order = np.argsort(-score)
    out = []
    while len(order):
        b = boxes[order[0]]
        ix0, iy0 = np.maximum(b[0], boxes[order, 0]), np.maximum(b[1], boxes[order, 1])
        ix1, iy1 = np.minimum(b[2], boxes[order, 2]), np.minimum(b[3], boxes[order, 3])
        inter = np.clip(ix1 - ix0, 0, None) * np.clip(iy1 - iy0, 0, None)
        area = (boxes[order, 2] - boxes[order, 0]) * (boxes[order, 3] - boxes[order, 1])
        iou = inter / (area + (b[2] - b[0]) * (b[3] - b[1]) - inter + 1e-12)
        grp = order[iou >= iou_thr]
        w = score[grp] / score[grp].sum()
        out.append(FaceDetection(float(score[order[0]]), (boxes[grp] * w[:, None]).sum(0), (kps[grp] * w[:, None, None]).sum(0)))
        order = order[iou < iou_thr]
    return out


def find_face(marker: FaceLandmarker, rgb: NDArray[np.uint8], *, refine: int = 1) -> Optional[FaceLandmarks]:
    """Detect the best face and its landmarks (re-cropped `refine` times), or None."""
    dets = marker.detect(rgb)
    if not dets:
        return None
    lm = marker.landmarks(rgb, dets[0])
    for _ in range(refine):
        lm = marker.refine(rgb, lm)
    return lm


def bake_texture(photo_rgb: NDArray[np.uint8], points_xy: NDArray, size: int = TEXTURE_SIZE) -> tuple[NDArray[np.uint8], NDArray[bool]]:
    """The photo warped into the canonical mesh's UV space: (size, size, 3) RGB and the covered mask.

    Each mesh triangle is mapped affinely from its landmark triangle in the photo to its UV triangle
    (v down, as in the pbtxt). Texels outside the mesh are filled from the nearest covered texel, so
    bilinear and mip-mapped lookups at the face's edge see skin, not black.
    """
    mesh = canonical_face_mesh()
    uv_px = mesh.uv * size
    tex = np.zeros((size, size, 3), np.uint8)
    covered = np.zeros((size, size), np.uint8)
    for tri in mesh.triangles:
        dst = uv_px[tri].astype(np.float32)
        src = points_xy[tri, :2].astype(np.float32)
        x0, y0 = np.floor(dst.min(0)).astype(int)
        x1, y1 = np.ceil(dst.max(0)).astype(int) + 1
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, size), min(y1, size)
        if x1 <= x0 or y1 <= y0:
            continue
        M = cv2.getAffineTransform(dst - np.float32([x0, y0]), src)
        patch = cv2.warpAffine(photo_rgb, M, (x1 - x0, y1 - y0), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                               borderMode=cv2.BORDER_REFLECT)
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillConvexPoly(m, np.round((dst - np.float32([x0, y0])) * 16).astype(np.int32), 1, lineType=cv2.LINE_8, shift=4)
        sel = m.astype(bool)
        tex[y0:y1, x0:x1][sel] = patch[sel]
        covered[y0:y1, x0:x1] |= m
    filled = cv2.inpaint(tex, (1 - covered).astype(np.uint8), 3, cv2.INPAINT_TELEA)
    return filled, covered.astype(bool)


def fade_sides(texture: NDArray[np.uint8], skin_rgb, size: int = TEXTURE_SIZE) -> NDArray[np.uint8]:
    """The texture faded to the plain skin tone where a frontal photo has no good view of the surface.

    A frontal photo sees the sides of the face at grazing angles, and the outermost landmark ring
    reaches past the cheeks onto hair and background; both would show as stripes when the head turns.
    The weight is 1 where the mesh faces the camera (normal z >= 0.65), 0 below normal z 0.35 and on
    the two outer rings of triangles, blurred so that the fade has no seam.
    """
    mesh = canonical_face_mesh()
    v = mesh.vertices[mesh.triangles]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    nz = n[:, 2] / np.linalg.norm(n, axis=1)
    edges, counts = np.unique(np.sort(mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0, return_counts=True)
    rim = np.isin(mesh.triangles, edges[counts == 1]).any(axis=1)
    rim = np.isin(mesh.triangles, mesh.triangles[rim]).any(axis=1)  # two rings of triangles
    w_tri = np.where(rim, 0.0, np.clip((nz - 0.35) / 0.3, 0.0, 1.0))
    weight = np.zeros((size, size), np.float32)
    for tri, w in zip(mesh.triangles, w_tri):
        cv2.fillConvexPoly(weight, np.round(mesh.uv[tri] * size * 16).astype(np.int32), float(w), lineType=cv2.LINE_8, shift=4)
    weight = cv2.GaussianBlur(weight, (0, 0), size / 64)[:, :, None]
    out = weight * texture.astype(np.float32) + (1 - weight) * np.asarray(skin_rgb, np.float32)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def skin_tone(texture: NDArray[np.uint8]) -> list[int]:
    """Median RGB of the cheeks and forehead (landmarks 50, 280, 151 neighbourhoods) of a baked texture."""
    mesh = canonical_face_mesh()
    n = texture.shape[0]
    vals = []
    for i in (50, 280, 151, 205, 425):
        u, v = (mesh.uv[i] * n).astype(int)
        vals.append(texture[max(v - 6, 0): v + 6, max(u - 6, 0): u + 6].reshape(-1, 3))
    return [int(x) for x in np.median(np.concatenate(vals), axis=0)]


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hpt4m.sim.face_bake", description=__doc__.splitlines()[0])
    ap.add_argument("photo", type=Path)
    ap.add_argument("--models", type=Path, required=True, help="folder with face_detection_short_range.tflite and face_landmark.tflite")
    ap.add_argument("--out", type=Path, required=True, help="texture PNG to write (a .json provenance card is written beside it)")
    ap.add_argument("--overlay", type=Path, help="also write the photo with its landmarks drawn")
    a = ap.parse_args(argv)
    bgr = cv2.imread(str(a.photo), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ModelError(f"{a.photo}: not a readable image")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    lm = find_face(FaceLandmarker(a.models), rgb, refine=2)
    if lm is None:
        raise ModelError(f"{a.photo}: no face found")
    tex, covered = bake_texture(rgb, lm.points)
    skin = skin_tone(tex)
    tex = fade_sides(tex, skin)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(a.out), cv2.cvtColor(tex, cv2.COLOR_RGB2BGR))
    card = {
        "source_photo": a.photo.name, "source_sha256": _sha256(a.photo),
        "models": {f: _sha256(a.models / f) for f in (DETECTOR_FILE, LANDMARK_FILE)},
        "models_from": "mediapipe==0.10.21 wheel (Apache-2.0), run with ai-edge-litert 2.3.0",
        "detection_score": round(lm.detection.score, 4), "landmark_presence": round(lm.presence, 4),
        "texture_size": TEXTURE_SIZE, "uv_covered_share": round(float(covered.mean()), 4),
        "skin_rgb": skin, "uv_convention": "canonical mesh pbtxt vertex buffer u, v (v down)",
    }
    rows = ",\n  ".join(json.dumps(p) for p in np.round(lm.points[:, :2], 2).tolist())  # one landmark a line
    a.out.with_suffix(".json").write_text(json.dumps(card, indent=1)[:-2] + f',\n "landmarks_px": [\n  {rows}\n ]\n}}\n')
    if a.overlay:
        ov = bgr.copy()
        for x, y in lm.points[:, :2]:
            cv2.circle(ov, (int(round(x)), int(round(y))), 2, (0, 255, 0), -1)
        cv2.imwrite(str(a.overlay), ov)
    print(f"{a.out}: face score {lm.detection.score:.3f}, presence {lm.presence:.3f}, skin {card['skin_rgb']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
