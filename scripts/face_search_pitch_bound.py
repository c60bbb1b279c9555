"""What face-search-room's search needs from a tracker that cannot see the face: `eval search` driven by the
simulator's true head position and yaw with the pitch held fixed (what a cold start from the body's yaw alone
would have to assume), against the true pose.

    python scripts/face_search_pitch_bound.py --pitch 12     # walking pitch: no type found, P = R = 0
    python scripts/face_search_pitch_bound.py --pitch 38     # the dwells' mean: type right, P = 1, R = 0.67
    python scripts/face_search_pitch_bound.py                # the true pose: P = R = 1

Not a tracker (it reads the ground truth): a bound, for the README's face-search-room row.
"""

from __future__ import annotations

import argparse
import json
from typing import Optional

import numpy as np

from hpt4m.config import Config
from hpt4m.evaluation.search import run_search, search_metrics
from hpt4m.geometry import R_to_euler, euler_to_R, invert_T, make_T
from hpt4m.sources import open_source
from hpt4m.sources.depth_range import fit_depth_range
from hpt4m.tracking import register_tracker
from hpt4m.types import HeadPose, TrackResult


class TruthYawTracker:
    """The true head pose, with its pitch replaced by `pitch` (radians; None: the true pose) and no roll."""

    pitch: Optional[float] = None

    def __init__(self, tracker_cfg=None) -> None:
        pass

    def reset(self) -> None:
        pass

    def close(self) -> None:
        pass

    def update(self, frame) -> TrackResult:
        T_world_camera = frame.truth.T_world_camera
        T = T_world_camera @ frame.truth.T_camera_head
        if self.pitch is not None:
            yaw, _, _ = R_to_euler(T[:3, :3])
            T = make_T(euler_to_R(yaw, self.pitch, 0.0), T[:3, 3])
        pose = HeadPose(T_camera_head=invert_T(T_world_camera) @ T, confidence=1.0, support=0, timestamp=frame.timestamp)
        return TrackResult(pose=pose, reason="", timings_ms={"total": 0.0})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pitch", type=float, help="held head pitch in degrees, positive down (default: the true pose)")
    ap.add_argument("--scene", default="synthetic:face-search-room")
    args = ap.parse_args()
    TruthYawTracker.pitch = None if args.pitch is None else float(np.radians(args.pitch))
    register_tracker("truth-yaw", TruthYawTracker)
    cfg = Config()
    cfg.tracker.kind = "truth-yaw"
    source = open_source(args.scene)
    fit_depth_range(cfg, source)
    try:
        run = run_search(source, cfg)
    finally:
        source.close()
    m = search_metrics(run.stage, run.records, run.objects, radius=cfg.ooi.instance_radius)
    keys = ("ooi_type", "type_right", "precision", "recall", "discovered_ratio", "truth_discoveries")
    print(json.dumps({"pitch_deg": args.pitch, **{k: m[k] for k in keys}}))


if __name__ == "__main__":
    main()
