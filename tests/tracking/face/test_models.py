"""The shipped face models: present, hashed as the provenance card says, and loadable in LiteRT."""

from __future__ import annotations

import hashlib
import re

import numpy as np
import pytest

from hpt4m.errors import ModelError
from hpt4m.tracking.face import models
from hpt4m.tracking.face.detector import DETECTORS, make_anchors


def test_every_file_matches_its_provenance_hash():
    card = (models.MODEL_DIR / "PROVENANCE.md").read_text()
    rows = dict(re.findall(r"^\| `([^`]+)` \| `[^`]+` \| `([0-9a-f]{64})` \|", card, flags=re.M))
    assert set(rows) == set(models.MODEL_SHA256), "the card and models.MODEL_SHA256 must list the same files"
    for name, digest in rows.items():
        assert hashlib.sha256((models.MODEL_DIR / name).read_bytes()).hexdigest() == digest, name
        assert models.MODEL_SHA256[name] == digest
    assert "Apache License" in (models.MODEL_DIR / "LICENSE").read_text()


def test_a_tampered_model_is_refused(tmp_path, monkeypatch):
    bad = tmp_path / "face_landmark.tflite"
    bad.write_bytes(b"not a model")
    monkeypatch.setattr(models, "MODEL_DIR", tmp_path)
    with pytest.raises(ModelError, match="sha256"):
        models.model_path("face_landmark.tflite")
    with pytest.raises(ModelError, match="missing"):
        models.model_path("face_detection_short_range.tflite")


@pytest.mark.parametrize("kind", sorted(DETECTORS))
def test_anchor_layout_matches_the_model(kind):
    name, size, layers = DETECTORS[kind]
    m = models.TFLiteModel(name)
    raw, logits = m.run(np.zeros((1, size, size, 3), np.float32))
    assert m.input_shape == (1, size, size, 3)
    assert raw.shape == (1, len(make_anchors(layers)), 16) and logits.shape[1] == raw.shape[1]


def test_canonical_face_axes():
    f = models.canonical_face()
    assert f.vertices.shape == (468, 3) and len(f.basis_ids) == len(f.basis_weights) > 30
    nose, right_eye, left_eye = f.vertices[1], f.vertices[33], f.vertices[263]
    assert nose[2] > right_eye[2] + 0.03  # z out of the face: the nose tip is in front
    assert left_eye[0] > 0 > right_eye[0]  # x to the subject's left
    assert (f.normals[:, 2] > 0).mean() > 0.9  # outward normals face +z on the whole
