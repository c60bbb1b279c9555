"""Voxel mean points, the flat falloff, the body-shadow rule of the visibility test and the x-ray truth."""

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.evaluation.thermal import hidden_from
from hpt4m.thermal import ThermalMap, VoxelStore, envelope_weights, point_keys, visible_from
from .thermal_scenes import INTR, head_looking_at, pixel_point, wall_frame


def test_voxel_mean_point_is_the_mean_of_its_points_and_survives_a_rebuild():
    st = VoxelStore(0.1, capacity=16)
    pts = np.array([[0.01, 0.02, 0.03], [0.05, 0.02, 0.09], [0.03, 0.08, 0.03], [0.51, 0.52, 0.53]], dtype=np.float32)
    keys = point_keys(pts, 0.1)
    slots, _ = st.integrate(keys, np.zeros((4, 3), np.uint8), 0.0, xyz=(pts[:, 0], pts[:, 1], pts[:, 2]))
    assert slots[0] == slots[1] == slots[2] != slots[3]
    np.testing.assert_allclose(st.points(slots[[0, 3]]), [pts[:3].mean(0), pts[3]], atol=1e-6)
    # the grid centre is only the cell's middle
    np.testing.assert_allclose(st.centres[slots[0]], [0.05, 0.05, 0.05], atol=1e-6)
    for i in range(40):  # grow the table: the sums move with the voxels
        k = point_keys(np.array([[i + 2.0, 0, 0]]), 0.1)
        st.integrate(k, np.zeros((1, 3), np.uint8), 1.0, xyz=(np.array([i + 2.0]), np.zeros(1), np.zeros(1)))
    np.testing.assert_allclose(st.points(st.find(keys[[0, 3]])), [pts[:3].mean(0), pts[3]], atol=1e-6)


def test_voxels_report_the_surface_point_not_the_grid_centre():
    cfg = Config()
    m = ThermalMap(cfg.thermal, cfg.camera)
    head, target = np.array([-0.8, -0.2, 1.5]), pixel_point(320, 240, 3.01)
    T = head_looking_at(head, target)
    for i in range(10):
        m.update(wall_frame(i / 30, i, wall_z=3.01), T, t=i / 30)
    c, h, _ = m.voxels()
    assert len(c) and h.max() > 0
    np.testing.assert_allclose(c[:, 2], 3.01, atol=1e-4)  # on the wall; the grid centres sit at 3.015


def test_flat_falloff_is_one_over_the_core_then_falls_to_the_rim():
    r = np.array([0.0, 0.03, 0.05, 0.15, 0.2499])
    pts = np.stack([np.full_like(r, 2.0), r, np.zeros_like(r)], 1)
    inside, w = envelope_weights(pts, np.zeros(3), np.array([1.0, 0, 0]), diameter=0.5, max_range=4.0, rim_weight=0.2,
                                 falloff="flat", falloff_core=0.05, falloff_power=2.0)
    assert inside.all()
    np.testing.assert_allclose(w[:3], 1.0, atol=1e-5)
    assert w[3] == pytest.approx(0.2 + 0.8 * 0.5**2, abs=1e-5)
    assert w[4] == pytest.approx(0.2, abs=1e-3)
    with pytest.raises(ValueError):
        envelope_weights(pts, np.zeros(3), np.array([1.0, 0, 0]), diameter=0.5, max_range=4.0, rim_weight=0.2, falloff="cone")


def test_space_behind_the_subjects_body_is_free_only_near_his_head():
    # depth image: the body (at 2 m) covers the left half; behind it the camera has not looked
    depth = np.full((INTR.height, INTR.width), 5.0, dtype=np.float32)
    depth[:, :320] = np.inf  # the body reads as free
    behind = np.full_like(depth, np.inf)
    behind[:, :320] = 2.0
    head = pixel_point(100, 240, 2.2)  # just behind the body surface, on the far side from the camera
    near, far = pixel_point(100, 240, 3.0), pixel_point(100, 240, 4.5)  # both behind the body from the camera
    kw = dict(step=0.05, margin=0.05, head_margin=0.1, tolerance=0.03)
    assert visible_from(head, np.array([near, far]), depth, INTR, **kw).all()  # no reach: the old rule
    vis = visible_from(head, np.array([near, far]), depth, INTR, behind=behind, reach=1.5, **kw)
    assert vis.tolist() == [True, False]


def test_xray_truth_spares_a_hit_inside_the_voxel_itself():
    # a floor at z = 0 seen from an eye at z = 1: a ray's hit is the floor
    def cast(o, d):
        t = np.where(d[:, 2] < 0, -o[:, 2] / np.minimum(d[:, 2], -1e-9), np.inf)
        return t.astype(np.float32)

    eye = np.array([0.0, 0.0, 1.0])
    on = np.array([[1.0, 0.0, 0.0]])  # on the floor
    below = np.array([[1.0, 0.0, -0.01]])  # a mean point 1 cm inside (an edge voxel's)
    deep = np.array([[1.0, 0.0, -0.5]])  # under the floor: hidden
    assert not hidden_from(eye, on, cast, tolerance=0.02)[0]
    assert not hidden_from(eye, below, cast, tolerance=0.005, voxel_size=0.03)[0]
    assert hidden_from(eye, below, cast, tolerance=0.005)[0]  # without the voxel rule it would count
    assert hidden_from(eye, deep, cast, tolerance=0.02, voxel_size=0.03)[0]


def test_air_in_a_tall_objects_camera_shadow_lets_the_gaze_reach_a_flat_object_behind_it():
    # a tall object 1 m from the camera covers u 200..340; the wall behind is at 3 m
    depth = np.full((INTR.height, INTR.width), 3.0, dtype=np.float32)
    depth[:, 200:340] = 1.0
    kw = dict(step=0.03, margin=0.05, head_margin=0.1, tolerance=0.03)
    shadowed = pixel_point(220, 240, 1.4)  # 40 cm behind the tall object from the camera: in its shadow
    head = pixel_point(600, 240, 1.4)  # off to the side, the line of sight runs through the shadow
    assert not visible_from(head, shadowed[None], depth, INTR, **kw)[0]  # every unseen space blocks
    assert visible_from(head, shadowed[None], depth, INTR, shadow_near=0.5, shadow_band=0.1, **kw)[0]
    inside = pixel_point(220, 240, 1.06)  # 6 cm behind its surface: inside the tall object's solid
    head_in = pixel_point(600, 240, 1.06)
    assert not visible_from(head_in, inside[None], depth, INTR, shadow_near=0.5, shadow_band=0.1, **kw)[0]
    far_head = pixel_point(600, 240, 1.4)
    far_target = pixel_point(210, 240, 1.4)  # shadowed space farther than shadow_near from the target still blocks
    assert not visible_from(far_head, far_target[None], depth, INTR, shadow_near=0.1, shadow_band=0.1, **kw)[0]
