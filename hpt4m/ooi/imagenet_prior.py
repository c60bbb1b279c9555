"""The backbone's own ImageNet head kept in the OOI model and blended with the trained head as a prior.

The trained head knows what the simulator draws; the ImageNet head (EfficientNet-Lite0's 1000-class layer, on the
backbone's *pretrained* last blocks) knows real power drills, mugs and bottles. `add_imagenet_prior` grafts that
head onto an exported model (it shares the frozen trunk, so one extra block and a 1x1 conv per crop) and blends:

    q     (N, 1000)  ImageNet probabilities;   p (N, C) the trained head's probabilities
    m_c = sum_k q_k * M_kc p_c / sum_c' M_kc' p_c'     ImageNet mass on class c, split among the classes an
                                                        ImageNet class maps to (two cups share "coffee mug") by p
    g   = sum_k mapped_k q_k                            ImageNet mass on mapped classes
    scores = (1 - w g) p + w m                          still sums to 1

So a crop ImageNet calls "power drill" at 0.95 becomes a drill whatever the trained head thought, one it calls
"coffee mug" becomes whichever cup the trained head prefers, and a crop ImageNet has no mapped name for (most of
the simulator's drawings, the background) keeps the trained head's scores. The graph's outputs are `scores` (the
blend), then `trained` (p) and `imagenet` (q), so `hpt4m classify` can show the evidence.
torch and onnx are needed only to build the graph (the `[train]` extra); running it needs onnxruntime alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError

# Our classes -> the ImageNet-1k classes (index, name) that are the same kind of object. Only classes a model has
# are used; a model with none of these classes gets no prior. Left out on purpose: "ping-pong ball" (white or
# orange, never our red ball; ImageNet calls the simulator's orange-white cup one) and "pill bottle" (ImageNet's
# name for that cup too).
IMAGENET_MAP: dict[str, list[tuple[int, str]]] = {
    "drill": [(740, "power drill")],
    "screwdriver": [(784, "screwdriver")],
    "paddle": [(693, "paddle")],
    "green_cup": [(504, "coffee mug"), (968, "tea cup"), (647, "measuring cup")],
    "orange_white_cup": [(504, "coffee mug"), (968, "tea cup"), (647, "measuring cup")],
    "green_bottle": [(898, "water bottle"), (737, "soda bottle"), (440, "beer bottle"), (907, "wine bottle"),
                     (899, "water jug")],
    "red_ball": [(852, "tennis ball"), (574, "golf ball"), (522, "croquet ball"), (429, "baseball")],
}
PRIOR_WEIGHT = 1.0  # w above: how far ImageNet evidence on a mapped class moves the scores
IMAGENET_NAMES_FILE = Path(__file__).resolve().parents[2] / "static" / "models" / "imagenet_classes.txt"
N_IMAGENET = 1000


def imagenet_names(path: Union[str, Path] = IMAGENET_NAMES_FILE) -> list[str]:
    """The 1000 ImageNet-1k class names in output order (one a line)."""
    names = Path(path).read_text().splitlines() if Path(path).is_file() else []
    if len(names) != N_IMAGENET:
        raise ModelError(f"{path}: expected the {N_IMAGENET} ImageNet class names, one a line; found {len(names)}")
    return names


def map_matrix(classes: list[str], mapping: dict[str, list[tuple[int, str]]]) -> NDArray[np.float32]:
    """(1000, C) 0/1: M[k, c] = 1 where ImageNet class k maps to our class c."""
    m = np.zeros((N_IMAGENET, len(classes)), np.float32)
    for c, name in enumerate(classes):
        for k, _ in mapping.get(name, []):
            m[k, c] = 1.0
    return m


def blend(p: NDArray, q: NDArray, m: NDArray, weight: float = PRIOR_WEIGHT) -> NDArray[np.float64]:
    """The blend of the module docstring in numpy: p (N, C), q (N, 1000), m (1000, C) -> (N, C)."""
    p, q = np.asarray(p, np.float64), np.asarray(q, np.float64)
    mapped = m.any(axis=1)
    share = (q * mapped) / np.maximum((p + 1e-6) @ m.T, 1e-12)
    mass = (p + 1e-6) * (share @ m)
    gate = (q * mapped).sum(axis=1, keepdims=True)
    return (1.0 - weight * gate) * p + weight * mass


def _branch_module(torch, backbone, tuned: int, mapping_matrix: NDArray[np.float32], weight: float):
    """torch module (maps, trained) -> (scores, imagenet): the pretrained top of the backbone, its ImageNet
    layer, and the blend. `maps` is the trunk's output: (N, C, h, w) before the last `tuned` blocks, or the
    pooled (N, 1280) features when tuned = 0."""
    import copy

    nn = torch.nn

    class Branch(nn.Module):
        def __init__(self):
            super().__init__()
            b = copy.deepcopy(backbone)  # the untuned ImageNet weights, apart from any copy being fine-tuned
            self.tuned = tuned
            self.blocks = nn.ModuleList(b._blocks[len(b._blocks) - tuned:]) if tuned else nn.ModuleList()
            self.conv_head, self.bn1, self.swish, self.fc = b._conv_head, b._bn1, b._swish, b._fc
            self.register_buffer("m", torch.from_numpy(mapping_matrix))
            self.register_buffer("mapped", torch.from_numpy(mapping_matrix.any(axis=1).astype(np.float32)))
            self.weight = float(weight)

        def forward(self, maps, p):
            x = maps
            if self.tuned:
                for block in self.blocks:
                    x = block(x)
                x = self.swish(self.bn1(self.conv_head(x))).mean(dim=(2, 3))
            q = torch.softmax(self.fc(x), dim=1)
            qm = q * self.mapped
            share = qm / torch.clamp((p + 1e-6) @ self.m.T, min=1e-12)
            mass = (p + 1e-6) * (share @ self.m)
            gate = qm.sum(dim=1, keepdim=True)
            return (1.0 - self.weight * gate) * p + self.weight * mass, q

    return Branch().eval()


def trunk_output(graph, tuned: int) -> str:
    """The tensor where train.py's graph leaves the frozen trunk: the first tuned block's input, or the pooled
    features the linear head reads when nothing was tuned."""
    prefix = "/top/" if tuned else "/head/"
    for node in graph.node:
        if node.name.startswith(prefix):
            return node.input[0]
    raise ModelError(f"the model graph has no {prefix}* node: not an `hpt4m train-ooi` EfficientNet-Lite0 export")


def add_imagenet_prior(model_path: Union[str, Path], card, *, out_path: Optional[Union[str, Path]] = None,
                       mapping: dict[str, list[tuple[int, str]]] = IMAGENET_MAP, weight: float = PRIOR_WEIGHT) -> dict:
    """Graft the ImageNet head and the blend onto a `train-ooi` model; write `out_path` (default: in place).

    card: the model's ModelCard; its `extra["backbone"]["tuned_blocks"]` says where the trunk ends. Returns the
    card section describing the prior (or {} when none of the model's classes has an ImageNet counterpart).
    """
    import contextlib
    import io
    import tempfile
    import warnings

    import onnx
    from onnx import compose

    from .training.backbone import import_torch, pretrained_backbone

    m = map_matrix(card.classes, mapping)
    if not m.any():
        return {}
    torch = import_torch()[0]
    model_path = Path(model_path)
    out_path = Path(out_path) if out_path is not None else model_path
    base = onnx.load(str(model_path))
    if any(o.name == "imagenet" for o in base.graph.output):
        raise ModelError(f"{model_path}: already carries the ImageNet prior")
    tuned = int((card.extra.get("backbone") or {}).get("tuned_blocks", 0))
    maps_name = trunk_output(base.graph, tuned)
    _rename_output(base.graph, card.output_name, "trained")

    branch = _branch_module(torch, pretrained_backbone(card.input_width), tuned, m, weight)
    maps_shape = _tensor_shape(base, maps_name, card)
    with tempfile.TemporaryDirectory(prefix="hpt4m_prior_") as tmp:
        path = Path(tmp) / "prior.onnx"
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")  # the TorchScript exporter's legacy notice
            torch.onnx.export(branch, (torch.zeros(*maps_shape), torch.full((1, len(card.classes)), 1.0 / len(card.classes))),
                              str(path), input_names=["maps", "p"], output_names=["scores", "imagenet"],
                              dynamic_axes={"maps": {0: "batch"}, "p": {0: "batch"}, "scores": {0: "batch"},
                                            "imagenet": {0: "batch"}}, opset_version=17, dynamo=False)
        prior = compose.add_prefix(onnx.load(str(path)), "prior/")
    base.graph.output.append(onnx.helper.make_tensor_value_info(maps_name, onnx.TensorProto.FLOAT, None))
    merged = compose.merge_models(base, prior, io_map=[(maps_name, "prior/maps"), ("trained", "prior/p")],
                                  outputs=["prior/scores", "trained", "prior/imagenet"])
    _rename_output(merged.graph, "prior/scores", card.output_name)
    _rename_output(merged.graph, "prior/imagenet", "imagenet")
    order = {card.output_name: 0, "trained": 1, "imagenet": 2}  # scores first: readers take output 0
    outs = sorted(merged.graph.output, key=lambda o: order[o.name])
    del merged.graph.output[:]
    merged.graph.output.extend(outs)
    onnx.checker.check_model(merged)
    tmp_out = out_path.with_name(out_path.name + ".tmp")
    onnx.save(merged, str(tmp_out))
    tmp_out.replace(out_path)
    return prior_card(card.classes, mapping, weight)


def prior_card(classes: list[str], mapping: dict[str, list[tuple[int, str]]], weight: float) -> dict:
    """The model card's `imagenet_prior` section: which ImageNet classes map to which of ours, and the blend."""
    return {
        "weight": weight,
        "blend": "scores = (1 - w g) p + w m: p the trained head, m the ImageNet mass on each class's mapped "
                 "ImageNet classes (split by p among classes sharing one), g the total mapped ImageNet mass",
        "outputs": {"trained": "the trained head alone (N, C)", "imagenet": "ImageNet-1k probabilities (N, 1000)"},
        "class_map": {c: [name for _, name in mapping[c]] for c in classes if mapping.get(c)},
        "class_map_indices": {c: [int(k) for k, _ in mapping[c]] for c in classes if mapping.get(c)},
        "imagenet_names": "static/models/imagenet_classes.txt (imagenet-classes 0.2.1 clean names, MIT)",
    }


def _rename_output(graph, old: str, new: str) -> None:
    for node in graph.node:
        node.output[:] = [new if o == old else o for o in node.output]
        node.input[:] = [new if i == old else i for i in node.input]
    for o in graph.output:
        if o.name == old:
            o.name = new


def _tensor_shape(model, name: str, card) -> tuple[int, ...]:
    """Shape of an intermediate tensor for a batch of one, by running the graph up to it."""
    import onnx
    import onnxruntime as ort

    probe = onnx.ModelProto()
    probe.CopyFrom(model)
    del probe.graph.output[:]
    probe.graph.output.append(onnx.helper.make_tensor_value_info(name, onnx.TensorProto.FLOAT, None))
    sess = ort.InferenceSession(probe.SerializeToString(), providers=["CPUExecutionProvider"])
    x = np.zeros((1, 3, card.input_height, card.input_width), np.float32)
    return tuple(sess.run(None, {card.input_name: x})[0].shape)


def apply_prior(model_path: Union[str, Path], *, weight: float = PRIOR_WEIGHT) -> dict:
    """Add the prior to a model and record it in its card (both rewritten); returns the card section ({} when
    none of the model's classes maps to ImageNet, leaving both files as they were)."""
    from .onnx_model import card_path_for, load_card, save_card

    card_path = card_path_for(model_path)
    card = load_card(card_path)
    section = add_imagenet_prior(model_path, card, weight=weight)
    if section:
        card.extra["imagenet_prior"] = section
        save_card(card, card_path)
    return section
