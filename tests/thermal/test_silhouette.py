"""The subject's depth silhouette (thermal.subject_mask: silhouette): on a real Kinect frame, against the
simulator's pixel truth, without a pose, and with no depth on the head."""

import cv2
import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.sources import open_source
from hpt4m.thermal import ThermalMap
from hpt4m.thermal.sampling import sample_grid
from hpt4m.thermal.silhouette import subject_silhouette
from hpt4m.types import Intrinsics
from ..paths import REAL

KINECT = REAL / "slambook2_kinect_rgbd" / "ch5_rgbd"
KINECT_INTR = Intrinsics(640, 480, 518.0, 519.0, 325.5, 253.5)  # the sample's README
HEAD, BODY = -2, -3  # GroundTruth.pixel_owner codes


def grid_of(depth: np.ndarray, intr: Intrinsics, stride: int = 4):
    g = sample_grid(intr, stride, 0)
    return g, depth.ravel()[g.flat].reshape(g.shape), g.ray_x.reshape(g.shape), g.ray_y.reshape(g.shape)


@pytest.mark.skipif(not (KINECT / "depth" / "5.pgm").is_file(), reason="no shared real RGB-D samples")
def test_on_a_real_kinect_frame_the_region_is_the_armchair_cut_at_the_floor_and_the_wall():
    # No real RGB-D sample shows a person; the armchair of frame 5 (2.5 m away, standing on the floor, a wall
    # 1.5 m behind it) stands in for one: the head is put 10 cm behind its back's surface.
    depth = cv2.imread(str(KINECT / "depth" / "5.pgm"), cv2.IMREAD_UNCHANGED).astype(np.float32) / 1000.0
    intr = KINECT_INTR
    # the floor's normal from a floor patch (the up a calibrated camera pose gives; the camera looks down)
    v, u = np.mgrid[400:470, 380:560]
    z = depth[v, u]
    P = np.stack([(u - intr.cx) / intr.fx * z, (v - intr.cy) / intr.fy * z, z], -1)[z > 0]
    centre = P.mean(0)
    up = np.linalg.svd(P - centre)[2][2]
    up = (up if up[1] < 0 else -up).astype(np.float32)
    u0, v0 = 380, 160
    ray = np.array([(u0 - intr.cx) / intr.fx, (v0 - intr.cy) / intr.fy, 1.0])
    surface = ray * depth[v0, u0]
    head = (surface + 0.1 * surface / np.linalg.norm(surface)).astype(np.float32)
    g, dg, rx, ry = grid_of(depth, intr)
    sil = subject_silhouette(dg, rx, ry, head, up)
    su, sv, sz = g.u[sil.ravel()], g.v[sil.ravel()], dg.ravel()[sil.ravel()]
    assert sil.sum() > 1000  # the chair, not a speck round the seed
    assert su.min() >= 290 and su.max() <= 500 and sv.min() >= 95 and sv.max() <= 360  # its box, drawn by eye
    assert sz.min() > 2.0 and sz.max() < 3.5  # nothing of the wall behind it (4 m and more)
    pts = np.stack([g.ray_x[sil.ravel()] * sz, g.ray_y[sil.ravel()] * sz, sz], 1)
    on_floor = ((pts - centre) @ up) < 0.02
    assert on_floor.mean() < 0.1  # the floor only in a ring round its feet (taken with them, as shoes would be)


@pytest.fixture(scope="module")
def sim_frame():
    with open_source("synthetic:clustered") as src:  # the subject behind a table, facing the camera
        return src.read()


def mask_vs_truth(frame, mask: str):
    """(subject sampled pixels masked, of all; object pixels masked; room and furniture pixels masked)."""
    cfg = Config()
    cfg.thermal.subject_mask, cfg.thermal.sample_jitter = mask, False
    u = ThermalMap(cfg.thermal, cfg.camera).update(frame, frame.truth.T_camera_head)
    owner = frame.truth.pixel_owner
    masked, kept = owner[u.body_uv[:, 1], u.body_uv[:, 0]], owner[u.point_uv[:, 1], u.point_uv[:, 0]]
    n_subject = np.count_nonzero(masked <= HEAD) + np.count_nonzero(kept <= HEAD)
    return np.count_nonzero(masked <= HEAD) / n_subject, np.count_nonzero(masked >= 0), np.count_nonzero(masked == -1)


def test_on_a_simulator_frame_the_silhouette_is_the_subject_and_nothing_else(sim_frame):
    subject, objects, room = mask_vs_truth(sim_frame, "silhouette")
    assert subject > 0.99 and objects == 0 and room == 0
    subject, objects, room = mask_vs_truth(sim_frame, "column")
    assert subject == 1.0 and objects == 0 and room > 20  # the column takes the table's far edge too


def test_without_a_pose_there_is_no_mask(sim_frame):
    g, dg, rx, ry = grid_of(sim_frame.depth, sim_frame.intrinsics)
    assert subject_silhouette(dg, rx, ry, None, np.array([0, -1, 0], np.float32)) is None
    cfg = Config()
    cfg.thermal.subject_mask = "silhouette"
    u = ThermalMap(cfg.thermal, cfg.camera).update(sim_frame, None)
    assert u.body_uv is None and u.n_body == 0 and len(u.point_uv) > 10000  # every point kept


def test_with_no_depth_on_the_head_the_body_is_still_found(sim_frame):
    owner = sim_frame.truth.pixel_owner
    holed = sim_frame.depth.copy()
    holed[owner == HEAD] = 0.0  # dark hair, a shiny helmet: no return anywhere on the head
    f = type(sim_frame)(**{**sim_frame.__dict__, "depth": holed})
    g, dg, rx, ry = grid_of(holed, f.intrinsics)
    T = f.truth.T_camera_head
    up = f.T_world_camera[2, :3].astype(np.float32)  # world z seen from the camera
    sil = subject_silhouette(dg, rx, ry, T[:3, 3].astype(np.float32), up).ravel()
    on = owner.ravel()[g.flat]
    body = (on == BODY) & (dg.ravel() > 0)
    assert sil[body].mean() > 0.98  # grown from the torso below the head
    assert not sil[on >= 0].any() and not sil[(on == -1) & (dg.ravel() > 0)].any()


def test_leaning_over_the_table_the_silhouette_leaves_the_objects_the_column_takes():
    # clustered's subject moved to the table's edge: his torso meets the table, the nearer objects lie 0.35 m
    # from his axis, inside the column's 0.4 m
    with open_source("synthetic:clustered", scene={"trajectory": {"position": [2.05, 2.5]}}) as src:
        frame = src.read()
    subject, objects, room = mask_vs_truth(frame, "silhouette")
    c_subject, c_objects, c_room = mask_vs_truth(frame, "column")
    assert c_subject == 1.0 and c_objects > 100 and c_room > 300
    assert subject > 0.98 and objects < 0.1 * c_objects and room < 0.1 * c_room


def test_low_percentile_is_numpys_linear_percentile():
    from hpt4m.thermal.silhouette import low_percentile

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 7, 101, 19200):
        for q in (0.0, 1.0, 37.5, 100.0):
            v = (rng.normal(size=n) * 2).astype(np.float32)
            assert low_percentile(v, q) == float(np.percentile(v, q)), (n, q)
