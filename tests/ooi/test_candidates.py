"""Object candidates: every bottle of the search room is found and named, the walls and the subject are not."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import OOIConfig
from hpt4m.ooi.candidates import CandidateParams, classify_candidates, find_candidates, find_candidates_and_support
from hpt4m.ooi.classify import make_classifier
from hpt4m.ooi.frontiers import FrontierMap
from hpt4m.sources import open_source
from hpt4m.types import Frame, Intrinsics


@pytest.fixture(scope="module")
def room_frame() -> Frame:
    # the scene's sensor stops at 4.5 m, short of two bottles; a longer range sees all four
    with open_source("synthetic:search-room", width=320, height=240, sensor={"range": {"max_range": 6.0}}) as src:
        return src.read()


def world(frame: Frame, p_cam) -> np.ndarray:
    T = frame.truth.T_world_camera
    return T[:3, :3] @ np.asarray(p_cam) + T[:3, 3]


def test_all_bottles_found_and_named(room_frame):
    f = room_frame
    T = f.truth.T_world_camera
    cands = find_candidates(f, T, T_camera_head=f.truth.T_camera_head, params=CandidateParams(stride=1))
    classify_candidates(cands, f.color, make_classifier(OOIConfig(classifier="classic")))
    bottles = [c for c in cands if c.best[0] == "green_bottle" and c.best[1] > 0.5]
    truth = [world(f, o.position_camera) for o in f.truth.objects]
    assert len(bottles) == len(truth) == 4
    for p in truth:
        d = min(np.linalg.norm(c.position_world - p) for c in bottles)
        assert d < 0.15, (p, d)
    head = world(f, f.truth.T_camera_head[:3, 3])
    assert all(np.linalg.norm(c.position_world[:2] - head[:2]) > 0.3 for c in cands)  # not the subject
    for c in cands:
        u0, v0, u1, v1 = c.box
        assert 0 <= u0 < u1 <= 320 and 0 <= v0 < v1 <= 240 and c.mask.shape == (v1 - v0, u1 - u0) and c.mask.any()


def test_flat_and_empty_views_give_no_candidates():
    intr = Intrinsics.from_fov(160, 120, 60.0)
    color = np.full((120, 160, 3), 120, np.uint8)
    assert find_candidates(Frame(color, np.zeros((120, 160), np.float32), intr, 0.0, 0), np.eye(4)) == []
    wall = Frame(color, np.full((120, 160), 2.0, np.float32), intr, 0.0, 0)  # one plane
    cands, support = find_candidates_and_support(wall, np.eye(4))
    assert cands == [] and support.shape == (120, 160) and support.mean() > 0.95


def test_frontiers_cover_the_unreached_half():
    xs, ys = np.meshgrid(np.arange(0, 2, 0.05), np.arange(0, 1, 0.05))
    floor = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], 1)
    fm = FrontierMap(cell=0.2, min_cells=2)
    assert fm.frontiers(floor).coverage_percent == 0.0
    fm.add_reached(floor[floor[:, 0] < 1.0])  # the gaze reached the left half
    res = fm.frontiers(floor)
    assert res.coverage_percent == pytest.approx(50.0)
    assert len(res.frontiers) == 1
    fr = res.frontiers[0]
    assert fr.percent_of_view == pytest.approx(50.0) and 1.3 < fr.centroid_world[0] < 1.7
    fm.add_reached(floor)
    assert fm.frontiers(floor).frontiers == [] and fm.frontiers(None).coverage_percent == 0.0
