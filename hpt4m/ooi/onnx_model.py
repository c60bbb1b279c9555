"""ONNX Runtime classifier over a model file and its model card (classes, input size, normalisation).

The card is a YAML file next to the model (`ooi.onnx` -> `ooi.yaml`) written by `hpt4m train-ooi`.
It, not this code, fixes the class list (in output order), the input size and the normalisation;
the model maps a (N, 3, H, W) float32 batch to (N, C) class probabilities (softmax included).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import cv2
import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from .classify import MASK_GREY, Classifier, check_crop, resolve_model_path

CARD_FORMAT = "hpt4m-ooi-card/1"
DEFAULT_MODEL = "static/models/ooi.onnx"


@dataclass
class ModelCard:
    """What a model expects and what it was trained on (the YAML card, validated)."""

    classes: list[str]  # in the order of the model's outputs
    input_width: int  # px
    input_height: int  # px
    mean: list[float]  # per RGB channel, in 0..255 pixel units: x = (pixel - mean) / std
    std: list[float]
    input_name: str = "input"
    output_name: str = "scores"
    extra: dict = field(default_factory=dict)  # the rest of the card (training data, accuracy, date, ...)

    def to_dict(self) -> dict:
        d = {
            "format": CARD_FORMAT,
            "classes": list(self.classes),
            "input": {
                "name": self.input_name, "width": self.input_width, "height": self.input_height,
                "layout": "NCHW", "color": "RGB", "mean": list(self.mean), "std": list(self.std),
                "resize": "pad to square with grey, then resize",
            },
            "output": {"name": self.output_name, "kind": "probabilities (softmax over classes)"},
        }
        d.update(self.extra)
        return d


def card_path_for(model_path: Union[str, Path]) -> Path:
    """The card that goes with a model file: the same name with a .yaml suffix."""
    return Path(model_path).with_suffix(".yaml")


def load_card(path: Union[str, Path]) -> ModelCard:
    """Read and validate a model card; ModelError names the file and the problem."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model card not found; it is written next to the model by `hpt4m train-ooi`")
    try:
        d = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise ModelError(f"{path}: unreadable model card: {e}") from None
    if not isinstance(d, dict):
        raise ModelError(f"{path}: a model card must be a YAML mapping, got {type(d).__name__}")
    try:
        classes, inp = d["classes"], d["input"]
        out = d.get("output", {}) or {}
        card = ModelCard(
            classes=[str(c) for c in classes],
            input_width=int(inp["width"]),
            input_height=int(inp["height"]),
            mean=[float(v) for v in inp["mean"]],
            std=[float(v) for v in inp["std"]],
            input_name=str(inp.get("name", "input")),
            output_name=str(out.get("name", "scores")),
            extra={k: v for k, v in d.items() if k not in ("format", "classes", "input", "output")},
        )
    except (KeyError, TypeError, ValueError) as e:
        raise ModelError(
            f"{path}: malformed model card ({type(e).__name__}: {e}); it needs classes (list), "
            "input.width, input.height, input.mean (3), input.std (3)"
        ) from None
    if not card.classes or len(set(card.classes)) != len(card.classes):
        raise ModelError(f"{path}: classes must be a non-empty list of distinct names, got {card.classes}")
    if len(card.mean) != 3 or len(card.std) != 3 or min(card.std) <= 0:
        raise ModelError(f"{path}: input.mean and input.std need 3 values each (std > 0), got {card.mean} / {card.std}")
    if not (8 <= card.input_width <= 1024 and 8 <= card.input_height <= 1024):
        raise ModelError(f"{path}: input size {card.input_width}x{card.input_height} px is outside 8..1024")
    return card


def save_card(card: ModelCard, path: Union[str, Path]) -> None:
    import yaml

    Path(path).write_text(yaml.safe_dump(card.to_dict(), sort_keys=False))


def letterbox(crop_rgb: NDArray[np.uint8], width: int, height: int) -> NDArray[np.uint8]:
    """Pad a (H, W, 3) crop with grey to the target aspect ratio (centred), then resize to (height, width, 3).

    Keeps the object's shape (an elongated bottle stays elongated); training and inference share it.
    """
    h, w = crop_rgb.shape[:2]
    target = width / height
    if w / h < target:
        pw, ph = round(h * target), h
    else:
        pw, ph = w, round(w / target)
    if (pw, ph) != (w, h):
        canvas = np.full((ph, pw, 3), MASK_GREY, np.uint8)
        y0, x0 = (ph - h) // 2, (pw - w) // 2
        canvas[y0:y0 + h, x0:x0 + w] = crop_rgb
        crop_rgb = canvas
    interp = cv2.INTER_AREA if pw > width else cv2.INTER_LINEAR
    return cv2.resize(crop_rgb, (width, height), interpolation=interp)


def preprocess(crops: list[NDArray[np.uint8]], card: ModelCard) -> NDArray[np.float32]:
    """(N, 3, H, W) float32 network input from N (h, w, 3) uint8 RGB crops, as the card says."""
    batch = np.empty((len(crops), card.input_height, card.input_width, 3), np.float32)
    for i, c in enumerate(crops):
        batch[i] = letterbox(c, card.input_width, card.input_height)
    batch -= np.asarray(card.mean, np.float32)
    batch /= np.asarray(card.std, np.float32)
    return np.ascontiguousarray(batch.transpose(0, 3, 1, 2))


def make_session(model_path: Union[str, Path], *, threads: int = 2):
    """An onnxruntime CPU session (graph optimisation on); ModelError names the file on failure."""
    import onnxruntime as ort

    model_path = Path(model_path)
    if not model_path.is_file():
        raise ModelError(f"{model_path}: model file not found; train one with `hpt4m train-ooi --out {model_path}`")
    so = ort.SessionOptions()
    so.intra_op_num_threads = int(threads)
    so.inter_op_num_threads = 1
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    so.log_severity_level = 3
    # the cores are shared with the tracker and the UI: idle threads sleep instead of spinning
    so.add_session_config_entry("session.intra_op.allow_spinning", "0")
    try:
        return ort.InferenceSession(str(model_path), so, providers=["CPUExecutionProvider"])
    except Exception as e:  # onnxruntime raises its own exception types for unreadable graphs
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ModelError(f"{model_path}: not a valid ONNX model ({msg}); re-train or re-copy the file") from None


class OnnxClassifier(Classifier):
    """A classifier over one ONNX model and its card; holds the onnxruntime session."""

    name = "onnx"

    def __init__(self, model_path: Union[str, Path], card_path: Optional[Union[str, Path]] = None, *, threads: int = 2) -> None:
        self.model_path = Path(model_path)
        self.card_path = Path(card_path) if card_path is not None else card_path_for(self.model_path)
        self.session = make_session(self.model_path, threads=threads)
        self.card = load_card(self.card_path)
        self.classes = list(self.card.classes)
        self._check_io()

    @classmethod
    def from_config(cls, cfg) -> "OnnxClassifier":
        model = resolve_model_path(getattr(cfg, "model", DEFAULT_MODEL))
        return cls(model, threads=getattr(cfg, "onnx_threads", 2))

    def _check_io(self) -> None:
        """The card's names and sizes must match the graph; say which file disagrees."""
        ins, outs = self.session.get_inputs(), self.session.get_outputs()
        where = f"{self.card_path} does not match {self.model_path}"
        # one output, or the ImageNet prior's three (scores, trained, imagenet; see imagenet_prior.py)
        if len(ins) != 1 or len(outs) not in (1, 3):
            raise ModelError(f"{self.model_path}: expected one input and one (or three) outputs, got {len(ins)} and {len(outs)}")
        if ins[0].name != self.card.input_name or outs[0].name != self.card.output_name:
            raise ModelError(
                f"{where}: the card names input/output {self.card.input_name!r}/{self.card.output_name!r}, "
                f"the model has {ins[0].name!r}/{outs[0].name!r}"
            )
        shape = ins[0].shape
        want = [3, self.card.input_height, self.card.input_width]
        if len(shape) != 4 or any(isinstance(s, int) and s != w for s, w in zip(shape[1:], want)):
            raise ModelError(f"{where}: the card says input (N, {', '.join(map(str, want))}), the model takes {shape}")
        n_out = outs[0].shape[-1] if outs[0].shape else None
        if not isinstance(n_out, int):  # symbolic: run once to see
            dummy = np.zeros((1, *want), np.float32)
            n_out = int(self.session.run(None, {ins[0].name: dummy})[0].shape[-1])
        if n_out != len(self.classes):
            raise ModelError(
                f"{where}: the card lists {len(self.classes)} classes ({', '.join(self.classes)}) "
                f"but the model outputs {n_out} scores; use the card written with this model"
            )

    def _scores(self, crops: list[NDArray[np.uint8]]) -> NDArray[np.float64]:
        x = preprocess(crops, self.card)
        (p,) = self.session.run([self.card.output_name], {self.card.input_name: x})
        return np.asarray(p, np.float64)

    @property
    def has_imagenet_prior(self) -> bool:
        """The graph carries the backbone's ImageNet head (outputs `trained` and `imagenet`)."""
        return [o.name for o in self.session.get_outputs()][1:] == ["trained", "imagenet"]

    def explain(self, crops: list[NDArray[np.uint8]]) -> dict[str, NDArray[np.float64]]:
        """Every output for checked (H, W, 3) uint8 crops: {"scores": (N, C)} and, with the ImageNet prior,
        "trained" (N, C) (the trained head alone) and "imagenet" (N, 1000)."""
        x = preprocess([check_crop(c, where=f"crop {i}") for i, c in enumerate(crops)], self.card)
        names = [o.name for o in self.session.get_outputs()]
        outs = self.session.run(names, {self.card.input_name: x})
        return {("scores" if n == self.card.output_name else n): np.asarray(v, np.float64) for n, v in zip(names, outs)}
