"""Objects of interest: classifiers that name what an ROI crop shows, and their training.

`make_classifier(cfg.ooi)` builds the configured classifier: `classic` (the thesis's OpenCV
colour-and-shape rules for red balls and green bottles) or `onnx` (an EfficientNet-Lite0 trained
with `hpt4m train-ooi`, run by onnxruntime; classes and input come from its model card).
Training (hpt4m.ooi.training, never imported at run time) needs the optional `[train]` extra (torch); the rest does not.
"""

from .classic import ClassicClassifier
from .classify import BACKGROUND, Classifier, CropError, make_classifier
from .onnx_model import ModelCard, OnnxClassifier, load_card

__all__ = [
    "BACKGROUND",
    "ClassicClassifier",
    "Classifier",
    "CropError",
    "ModelCard",
    "OnnxClassifier",
    "load_card",
    "make_classifier",
]
