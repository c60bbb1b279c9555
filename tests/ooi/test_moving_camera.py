"""The OOI stage with a moving camera: candidate passes on camera motion, merged into one set of world-frame
instances, and a pass's object boxes carried into the moved camera's view."""

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.engine import Engine
from hpt4m.ooi.candidates import find_candidates, reproject_candidates
from hpt4m.ooi.stage import candidate_params
from hpt4m.sources import open_source
from tests.helpers import FAST_PATH



def _iou(a, b):
    iw = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = iw * ih
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


def test_reprojected_boxes_match_a_new_pass():
    cfg = Config()
    with open_source("synthetic:clustered", width=320, height=240, scene=FAST_PATH) as src:
        src.seek(30)
        a = src.read()
        src.seek(60)  # 0.3 m further, turned 12 degrees
        b = src.read()
    kw = dict(params=candidate_params(cfg.ooi, cfg.thermal.body_radius))
    ca = find_candidates(a, a.T_world_camera, T_camera_head=a.truth.T_camera_head, **kw)
    cb = find_candidates(b, b.T_world_camera, T_camera_head=b.truth.T_camera_head, **kw)
    assert len(ca) >= 4 and len(cb) >= 4
    moved = reproject_candidates(ca, b.T_world_camera, b.intrinsics, voxel=cfg.ooi.candidate_voxel)
    matched = 0
    for m in moved:
        d = [np.linalg.norm(c.position_world - m.position_world) for c in cb]
        k = int(np.argmin(d))
        if d[k] < 0.05:  # the same object found by both passes
            matched += 1
            assert _iou(m.box, cb[k].box) > 0.5, (m.box, cb[k].box)
            assert m.mask.shape == (m.box[3] - m.box[1], m.box[2] - m.box[0]) and m.mask.mean() > 0.2
        # the stale box of pass A would be off: the camera moved the objects across the image
    assert matched >= 4
    stale = [_iou(x.box, y.box) for x, y in zip(ca, moved)]
    assert min(stale) < 0.5


@pytest.mark.parametrize("moving", [False, True])
def test_candidate_passes_follow_the_camera(moving):
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.ooi.classifier = "classic"
    cfg.ooi.search_mode = "sync"
    cfg.ooi.candidate_every = 1000  # a still camera: one pass
    opts = {"scene": FAST_PATH} if moving else {}
    passes = set()
    engine = Engine(cfg)
    try:
        with open_source("synthetic:clustered", width=320, height=240, **opts) as src:
            for i in range(0, 90, 3):
                src.seek(i)
                res = engine.step(src.read())
                passes.add(res.ooi.candidates_frame)
        insts = engine.ooi.map.instances_all
    finally:
        engine.ooi.close()
    passes.discard(-1)
    if not moving:
        assert len(passes) == 1
        return
    # 0.9 m of driving at candidate_move 0.15 m: a pass every 0.15 m or so
    assert len(passes) >= 4
    # the passes merged by world position: the red ball, seen by every pass, is one instance
    ball = np.array([1.5, 2.5, 0.79])
    near = [i for i in insts if np.linalg.norm(i.position_world - ball) < 0.1]
    assert len(near) == 1 and near[0].n_seen >= 3, [(i.cls, i.position_world, i.n_seen) for i in insts]
