"""Labelled crop sets for training the OOI classifier: the container, merging two sets, the held-out split."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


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
