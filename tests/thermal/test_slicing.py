"""hpt4m.thermal.slicing: slice thresholds, clusters cut into image ROIs, crops and the attended ROI, on hand-built views."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.geometry import project_points
from hpt4m.thermal.slicing import SliceView, attended, roi_crop, slice_threshold
from hpt4m.thermal.voxels import coords_to_keys, keys_to_centres
from hpt4m.types import Intrinsics

VS = 0.1
INTR = Intrinsics(100, 80, 100.0, 100.0, 50.0, 40.0)
# cluster A: two touching voxels 2 m ahead, right of centre; cluster B: two voxels to the left; C: one voxel behind
A = [(0, 0, 20), (1, 0, 20)]
B = [(-6, 0, 20), (-5, 0, 20)]
C = [(0, 0, -20)]


def view(coords, heat, *, pix=(), stride=2, padding=0, min_voxels=1, current=None) -> SliceView:
    """A SliceView of warm voxels at `coords` (world = camera frame) with `heat`; pix: (v, u, warm index) pixels."""
    keys = coords_to_keys(np.array(coords))
    centres = keys_to_centres(keys, VS).astype(np.float32)
    uv, z = project_points(centres, INTR)
    pv, pu, pw = (np.array(c, dtype=np.intp) for c in zip(*pix)) if pix else (np.zeros(0, np.intp),) * 3
    return SliceView(keys, np.array(heat, np.float32), centres, uv, z, pv, pu, pw, stride, INTR, padding, min_voxels,
                     None if current is None else np.array(current, np.float32))


def test_slice_threshold_known_levels():
    heat = np.array([0.2, 0.8, 0.4], np.float32)
    assert slice_threshold(heat, 50.0) == pytest.approx(0.4)
    assert slice_threshold(heat, 25.0) == pytest.approx(0.6)
    assert slice_threshold(heat, 100.0) == 1e-6  # everything warm
    assert slice_threshold(np.zeros(3, np.float32), 50.0) == 1e-6
    assert slice_threshold(np.zeros(0, np.float32), 50.0) == np.inf


def test_two_clusters_ranked_by_heat_with_their_boxes_and_centroids():
    rois = view(A + B, [1.0, 0.8, 0.3, 0.3]).cut(100.0)
    assert [r.rank for r in rois] == [0, 1] and [r.n_voxels for r in rois] == [2, 2]
    a, b = rois
    assert a.total_heat == pytest.approx(1.8) and b.total_heat == pytest.approx(0.6)
    # A's centres (0.05, 0.05, 2.05) and (0.15, 0.05, 2.05) project to u 52.44 and 57.32, v 42.44
    assert a.box == (52, 42, 59, 44) and a.size == (7, 2) and a.mask.shape == (2, 7) and not a.mask.any()
    # heat-weighted: x = (1.0 * 0.05 + 0.8 * 0.15) / 1.8
    assert np.allclose(a.centroid_world, [0.17 / 1.8, 0.05, 2.05], atol=1e-6)
    assert b.box == (23, 42, 30, 44) and np.allclose(b.centroid_world, [-0.5, 0.05, 2.05], atol=1e-6)
    assert a.slice_percent == b.slice_percent == 100.0


def test_a_tighter_slice_keeps_only_the_hot_core():
    v = view(A + B, [1.0, 0.8, 0.3, 0.3])
    assert [r.n_voxels for r in v.cut(50.0)] == [2]  # threshold 0.5: B is out
    (core,) = v.cut(10.0)  # threshold 0.9: only A's hottest voxel
    assert core.n_voxels == 1 and core.total_heat == pytest.approx(1.0)
    assert np.allclose(core.centroid_world, [0.05, 0.05, 2.05], atol=1e-6)
    (top,) = v.cut(0.0)  # threshold the maximum itself: the hottest voxel alone
    assert top.n_voxels == 1 and top.total_heat == pytest.approx(1.0)


def test_small_clusters_are_dropped_and_the_rest_keep_consecutive_ranks():
    rois = view(A + [(-6, 0, 20)], [1.0, 0.8, 0.9], min_voxels=2).cut(100.0)
    assert len(rois) == 1 and rois[0].rank == 0 and rois[0].n_voxels == 2


def test_pixels_of_a_cluster_fill_its_mask_at_the_stride():
    # one sampled pixel (v 10, u 20) whose point lies in B's first voxel: it stands for a 2 x 2 block
    (b,) = view(B, [0.5, 0.5], pix=[(10, 20, 0)]).cut(100.0)
    assert b.box == (20, 10, 30, 44)  # the box reaches up to the pixel block
    assert np.argwhere(b.mask).tolist() == [[0, 0], [0, 1], [1, 0], [1, 1]]


def test_padding_is_clipped_to_the_image():
    (a,) = view(A, [1.0, 1.0], padding=60).cut(100.0)
    assert a.box == (0, 0, 100, 80) and a.mask.shape == (80, 100)


def test_a_cluster_behind_the_camera_gives_no_roi():
    assert view(C, [1.0]).cut(100.0) == []
    rois = view(A + C, [0.5, 0.5, 1.0]).cut(100.0)
    assert len(rois) == 1 and rois[0].n_voxels == 2 and rois[0].rank == 0


def test_attended_is_the_cluster_heated_now_not_the_hottest():
    v = view(A + B, [1.0, 0.8, 0.3, 0.3], current=[0.0, 0.0, 0.6, 0.5])
    rois = v.cut(100.0)
    assert [r.attention for r in rois] == pytest.approx([0.0, 1.1])
    assert attended(rois) is rois[1]
    cold = view(A + B, [1.0, 0.8, 0.3, 0.3]).cut(100.0)  # nothing heats now: the hottest
    assert attended(cold) is cold[0] and attended([]) is None


def test_roi_crop_cuts_the_box_and_greys_outside_the_mask():
    color = np.arange(80 * 100 * 3, dtype=np.uint32).reshape(80, 100, 3).astype(np.uint8)
    (b,) = view(B, [0.5, 0.5], pix=[(10, 20, 0)]).cut(100.0)
    crop = roi_crop(color, b)
    assert crop.shape == (34, 10, 3) and np.array_equal(crop, color[10:44, 20:30])
    masked = roi_crop(color, b, masked=True, fill=7)
    assert np.array_equal(masked[:2, :2], color[10:12, 20:22]) and (masked[2:] == 7).all() and (masked[:2, 2:] == 7).all()
    crop[:] = 0
    assert color[10:44, 20:30].any()  # a copy, not a view


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.01, 1.0), min_size=4, max_size=4), st.floats(1.0, 100.0))
def test_every_voxel_at_or_above_the_threshold_is_in_exactly_one_roi(heat, level):
    v = view(A + B, heat)
    rois = v.cut(level)
    thr = slice_threshold(np.array(heat, np.float32), level)
    kept = sum(h >= thr for h in np.array(heat, np.float32))
    assert sum(r.n_voxels for r in rois) == kept
    assert [r.rank for r in rois] == list(range(len(rois)))
    assert all(x.total_heat >= y.total_heat for x, y in zip(rois, rois[1:]))
    for r in rois:
        u0, v0, u1, v1 = r.box
        assert 0 <= u0 < u1 <= INTR.width and 0 <= v0 < v1 <= INTR.height and r.mask.shape == (v1 - v0, u1 - u0)
