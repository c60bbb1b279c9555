"""Classifiers for the OOI tests: real ones wrapped so a test controls when they answer."""

from __future__ import annotations

import threading

from hpt4m.ooi.classify import Classifier


class GatedClassifier(Classifier):
    """The classic classifier, held inside each call until the test opens the gate: a heavy network that
    stays busy for as long as the test needs, with no clock involved."""

    def __init__(self, inner: Classifier) -> None:
        self.inner, self.classes = inner, inner.classes
        self.calls = self.n_crops = 0
        self.threads: set[str] = set()
        self.started = threading.Event()  # set when a call has begun
        self.gate = threading.Event()  # calls return only once this is set

    def _scores(self, crops):
        self.calls += 1
        self.n_crops += len(crops)
        self.threads.add(threading.current_thread().name)
        self.started.set()
        assert self.gate.wait(30.0), "the test never opened the gate"
        return self.inner._scores(crops)
