"""A moving camera keeps one world-frame map: the simulator's moving scene, recorded to a ROS2 bag with /tf and read
back through the bag reader, heats the looked-at object at the same world spot as its static-camera twin."""

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.geometry import invert_T
from hpt4m.sources import open_source
from hpt4m.sources.rosbag import Rosbag2Writer
from hpt4m.thermal import ThermalMap
from hpt4m.thermal.occlusion.visibility import reproject_depth
from hpt4m.thermal.sampling import sample_grid
from tests.helpers import FAST_PATH, synthetic_frames

W, H = 160, 120


def _frames(moving: bool, idx, **opts):
    if moving:
        opts["scene"] = FAST_PATH
    return synthetic_frames("clustered", idx, width=W, height=H, **opts)


def test_background_depth_reprojected_into_the_moved_view():
    quiet = {"depth_noise": {"enabled": False}, "quantisation": {"enabled": False}}
    a, b = _frames(True, [30, 60], sensor=quiet)  # 0.3 m apart, turned about 12 degrees
    grid = sample_grid(a.intrinsics, 2, 0)
    da, db = a.depth.ravel()[grid.flat], b.depth.ravel()[grid.flat]
    got = reproject_depth(da, grid, a.intrinsics, invert_T(b.T_world_camera) @ a.T_world_camera)
    both = (got > 0) & (db > 0)
    assert both.sum() > 0.7 * (db > 0).sum()  # most of the new view was seen from the old one (its edge is new)
    err = np.abs(got[both] - db[both])
    # a cell re-projected onto the new grid is up to half a cell off: a few mm on the slanted table and floor
    assert np.median(err) < 0.01 and (err < 0.05).mean() > 0.85  # edges and the subject's moving arms differ
    # without re-projection the same pixels would disagree widely: the camera did move
    assert np.median(np.abs(da[both] - db[both])) > 3 * np.median(err)


def _hot(tm: ThermalMap):
    c, h, _ = tm.voxels(0.0)
    hot = h >= 0.5 * h.max()
    return c[hot].astype(np.float64), h[hot]


def _run_map(frames, heads) -> ThermalMap:
    cfg = Config()
    cfg.thermal.stride = 1  # 160x120 at stride 1 samples like 640x480 at the default 4
    tm = ThermalMap(cfg.thermal, cfg.camera)
    for f, T_camera_head in zip(frames, heads):
        tm.update(f, T_camera_head)
    return tm


@pytest.fixture(scope="module")
def moving_bag(tmp_path_factory):
    idx = list(range(0, 150, 3))  # the first 5 s at 10 fps: the turn to the drill and most of its dwell
    frames = _frames(True, idx)
    bag = tmp_path_factory.mktemp("bag") / "moving"
    with Rosbag2Writer(bag, frames[0].intrinsics) as w:
        for f in frames:
            w.write(f)
    return bag, frames


def test_poses_read_back_from_the_bag_match_the_simulator(moving_bag):
    bag, frames = moving_bag
    with open_source(bag) as src:
        info = src.info()
        got = list(src)
    assert info["world_frame"] == "map" and info["camera_frame"] == "camera_color_optical_frame"
    assert "moving" in info["camera_pose"]
    assert len(got) == len(frames)
    for g, f in zip(got, frames):
        assert np.allclose(g.T_world_camera, f.T_world_camera, atol=1e-6)
    moved = np.linalg.norm(got[-1].T_world_camera[:3, 3] - got[0].T_world_camera[:3, 3])
    assert moved > 1.0


def test_moving_bag_heats_the_drill_where_the_static_camera_does(moving_bag):
    bag, sim_frames = moving_bag
    heads = [f.truth.T_camera_head for f in sim_frames]  # the bag holds no ground truth: the head comes from the sim
    with open_source(bag) as src:
        moving = _run_map(list(src), heads)
    static_frames = _frames(False, [f.index for f in sim_frames])
    static = _run_map(static_frames, [f.truth.T_camera_head for f in static_frames])
    drill = next(o for o in static_frames[-1].truth.objects if o.name == "drill")
    drill_w = static_frames[-1].T_world_camera[:3, :3] @ drill.position_camera + static_frames[-1].T_world_camera[:3, 3]
    (cm, hm), (cs, hs) = _hot(moving), _hot(static)
    cen_m, cen_s = np.average(cm, axis=0, weights=hm), np.average(cs, axis=0, weights=hs)
    # one world map: both hot slices lie on the drill (its box, grown by a 3 cm voxel). The moving camera sees the
    # drill from 40 degrees either side, more of its surface than the static one, so the centroids differ by less
    # than half the drill, not by nothing
    for c in (cen_m, cen_s):
        assert np.all(np.abs(c - drill_w) <= drill.size / 2 + 0.03), (c, drill_w, drill.size)
    assert np.linalg.norm(cen_m - cen_s) < drill.size.max() / 2
    # not smeared along the camera's 1.2 m path (world y): the hot region is about as compact as the static one's
    spread_m = np.sqrt(np.average((cm - cen_m) ** 2, axis=0, weights=hm))
    spread_s = np.sqrt(np.average((cs - cen_s) ** 2, axis=0, weights=hs))
    assert np.all(spread_m < 1.5 * spread_s + 0.01), (spread_m, spread_s)
