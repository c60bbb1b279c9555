"""The face models: MediaPipe's .tflite files under static/models/face/, their hashes, and the canonical face.

The .tflite files come out of the `mediapipe==0.10.21` wheel (see static/models/face/PROVENANCE.md); they run in
LiteRT (`ai-edge-litert`), so the `mediapipe` package itself (numpy < 2) is not needed.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ...config import STATIC_DIR
from ...errors import DependencyError, ModelError

MODEL_DIR = STATIC_DIR / "models" / "face"

# sha256 of every shipped file (checked by tests/tracking/face/test_models.py and, cheaply, on load)
MODEL_SHA256 = {
    "face_detection_short_range.tflite": "bbff11cebd1eb27a1e004cae0b0e63ec8c551cbf34a4451148b4908b8db3eca8",
    "face_detection_full_range_sparse.tflite": "2c3728e6da56f21e21a320433396fb06d40d9088f2247c05e5635a688d45dfe1",
    "face_landmark.tflite": "1055cb9d4a9ca8b8c688902a3a5194311138ba256bcc94e336d8373a5f30c814",
    "geometry_pipeline_metadata_landmarks.pbtxt": "55ca7c4c7bf195673b9d12a1b5d49d4b9c82b5ade8fed4b565496590866e359d",
}


def model_path(name: str) -> Path:
    """Path of a shipped face model file; ModelError when it is missing or its hash differs."""
    p = MODEL_DIR / name
    if not p.is_file():
        raise ModelError(f"face model {p} is missing (it ships with the repository under static/models/face/)")
    digest = hashlib.sha256(p.read_bytes()).hexdigest()
    if digest != MODEL_SHA256.get(name):
        raise ModelError(f"face model {p}: sha256 {digest} differs from the provenance card's {MODEL_SHA256.get(name)}")
    return p


class TFLiteModel:
    """One .tflite model in a LiteRT interpreter: `run(x)` -> list of output arrays (batch dim kept)."""

    def __init__(self, name: str, threads: int = 2) -> None:
        try:
            from ai_edge_litert.interpreter import Interpreter
        except ImportError as e:  # pragma: no cover - a runtime dependency in pyproject
            raise DependencyError("the face tracker needs ai-edge-litert (pip install ai-edge-litert==2.3.0)") from e
        self.name = name
        self.interp = Interpreter(model_path=str(model_path(name)), num_threads=threads)
        self.interp.allocate_tensors()
        inp = self.interp.get_input_details()[0]
        self.input_index = inp["index"]
        self.input_shape = tuple(int(s) for s in inp["shape"])
        self.output_indices = [d["index"] for d in self.interp.get_output_details()]

    def run(self, x: NDArray[np.float32]) -> list[NDArray[np.float32]]:
        if x.shape != self.input_shape:
            raise ModelError(f"{self.name}: input shape {x.shape}, expected {self.input_shape}")
        self.interp.set_tensor(self.input_index, np.ascontiguousarray(x, dtype=np.float32))
        self.interp.invoke()
        return [self.interp.get_tensor(i).copy() for i in self.output_indices]


@dataclass(frozen=True)
class CanonicalFace:
    """MediaPipe's canonical face in metres, in the mesh's own axes (x to the subject's left, y up, z out of the face).

    vertices (468, 3); triangles (T, 3); normals (468, 3) outward vertex normals; basis_ids / basis_weights:
    the landmarks and weights of MediaPipe's own weighted Procrustes fit.
    """

    vertices: NDArray[np.float64]
    triangles: NDArray[np.int64]
    normals: NDArray[np.float64]
    basis_ids: NDArray[np.int64]
    basis_weights: NDArray[np.float64]


def _vertex_normals(v: NDArray, tri: NDArray) -> NDArray[np.float64]:
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, tri[:, k], fn)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    # orient outward: on a face the normals point mostly to +z (out of the face)
    if (n[:, 2] < 0).mean() > 0.5:
        n = -n
    return n


@lru_cache(maxsize=1)
def canonical_face() -> CanonicalFace:
    """The canonical face, parsed from the geometry pipeline metadata (the pbtxt's vertex buffer is x y z u v)."""
    text = model_path("geometry_pipeline_metadata_landmarks.pbtxt").read_text()
    vb = np.array(re.findall(r"vertex_buffer:\s*(\S+)", text), dtype=np.float64).reshape(-1, 5)
    tri = np.array(re.findall(r"index_buffer:\s*(\d+)", text), dtype=np.int64).reshape(-1, 3)
    basis = re.findall(r"landmark_id:\s*(\d+)\s+weight:\s*(\S+)", text)
    v = vb[:, :3] / 100.0  # centimetres -> metres
    if len(v) != 468:
        raise ModelError(f"canonical face: {len(v)} vertices, expected 468")
    return CanonicalFace(
        vertices=v, triangles=tri, normals=_vertex_normals(v, tri),
        basis_ids=np.array([int(i) for i, _ in basis]), basis_weights=np.array([float(w) for _, w in basis]),
    )
