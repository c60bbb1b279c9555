"""Slice search on a real ThermalMap.slice_view(): with two warm clusters it classifies the attended one.

The two-balls scene dwells 4 s on the left ball, turns for 1.2 s, then dwells on the right ball. Half a second
into the second dwell the left ball is still the hottest cluster, but the right ball is the one heating now:
that is the one the subject attends and the one slice search must crop and classify.
"""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import Config, OOIConfig
from hpt4m.engine import Engine
from hpt4m.ooi.classify import make_classifier
from hpt4m.ooi.slice_search import slice_search
from hpt4m.sources import open_source

LEVEL = 50.0  # % slice: at 100% the right ball's cluster still takes in the bench top


def world(r, name: str) -> np.ndarray:
    o = next(o for o in r.frame.truth.objects if o.name == name)
    return (r.T_world_camera @ np.append(o.position_camera, 1.0))[:3]


@pytest.fixture(scope="module")
def second_dwell():
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.ooi.stage = False
    with Engine(cfg) as eng, open_source("synthetic:two-balls") as src:
        for _ in range(int(30 * (4.0 + 1.2 + 0.6))):
            r = eng.step(src.read())
        yield eng, r


def test_the_attended_cluster_is_classified_not_the_hottest(second_dwell):
    eng, r = second_dwell
    assert r.frame.truth.looking_at == "ball_right"
    view = eng.thermal.slice_view()
    rois = view.cut(LEVEL)
    assert len(rois) == 2  # both balls are warm at this level, and nothing else
    left, right = world(r, "ball_left"), world(r, "ball_right")

    def near(roi, p):
        return np.linalg.norm(np.asarray(roi.centroid_world) - p) < 0.15
    hottest = max(rois, key=lambda x: x.total_heat)
    assert near(hottest, left)  # the memory of the first look is still the hottest cluster
    res = slice_search(view, r.frame.color, make_classifier(OOIConfig(classifier="classic")), levels=(LEVEL,))
    chosen = res.levels[0].roi
    assert chosen is not None and near(chosen, right)  # ... but the right ball, heated now, is what gets classified
    assert res.levels[0].scores and res.best_class == "red_ball"
