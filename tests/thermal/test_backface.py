"""Surface normals from the depth grid and the thermal map's back-face test, on frames whose answer is known."""

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.thermal import ThermalMap, VoxelStore
from hpt4m.thermal.normals import facing, grid_normals
from hpt4m.types import Frame
from .thermal_scenes import INTR, head_looking_at

ROWS, COLS = 60, 80
V, U = np.mgrid[0:ROWS, 0:COLS]
GX = ((U - 40) / 60.0).astype(np.float32)
GY = ((V - 30) / 60.0).astype(np.float32)
SPACING = 1 / 60.0


def normals_of(depth, cells):
    return grid_normals(depth.astype(np.float32), GX, GY, np.asarray(cells), spacing=SPACING)


def test_a_wall_facing_the_camera_has_the_normal_minus_z():
    n = normals_of(np.full((ROWS, COLS), 2.0), [0, 30 * COLS + 40, ROWS * COLS - 1])  # corners need one-sided steps
    np.testing.assert_allclose(n, [[0, 0, -1]] * 3, atol=1e-6)


def test_a_tilted_plane_gets_its_own_normal_facing_the_camera():
    # plane z = 2 + 0.5 x: along a ray (gx, gy), z = 2 / (1 - 0.5 gx); normal (0.5, 0, -1) normalised
    depth = 2.0 / (1.0 - 0.5 * GX)
    n = normals_of(depth, [30 * COLS + 10, 30 * COLS + 40, 50 * COLS + 70])
    np.testing.assert_allclose(n, np.tile(np.array([0.5, 0, -1]) / np.sqrt(1.25), (3, 1)), atol=1e-5)


def test_an_edge_takes_its_normal_from_its_own_side_and_lone_or_cliff_pixels_have_none():
    depth = np.full((ROWS, COLS), 3.0)
    depth[:, :40] = 1.0  # a near box face on the left, the wall behind on the right
    n = normals_of(depth, [30 * COLS + 39, 30 * COLS + 40])
    np.testing.assert_allclose(n, [[0, 0, -1], [0, 0, -1]], atol=1e-6)
    lone = np.zeros((ROWS, COLS))
    lone[30, 40] = 2.0  # no neighbour returns
    assert not normals_of(lone, [30 * COLS + 40]).any()
    assert not normals_of(np.zeros((ROWS, COLS)), [5]).any()  # no return at the cell itself
    cliff = np.full((ROWS, COLS), 1.0)
    cliff[:, 41:] = 3.0
    cliff[:, 39] = 3.0  # a one-pixel ridge: both horizontal neighbours jump 2 m
    assert not normals_of(cliff, [30 * COLS + 40]).any()


def test_facing_is_the_cosine_to_the_eye_and_zero_for_unknown_normals():
    pts = np.array([[0, 0, 2.0], [0, 0, 2.0], [1, 0, 2.0]])
    nrm = np.array([[0, 0, -1.0], [0, 0, 1.0], [0, 0, 0.0]])
    np.testing.assert_allclose(facing(nrm, pts, np.zeros(3)), [1.0, -1.0, 0.0], atol=1e-6)


def test_voxel_normals_average_over_observations_and_survive_a_rebuild():
    st = VoxelStore(0.1)
    slots, _ = st.integrate(np.array([5, 5, 9], dtype=np.int64), np.zeros((3, 3), np.uint8), 0.0)
    st.add_normals(slots, np.array([[0, 0, 1.0], [0, 1.0, 0], [0, 0, 0]]))
    np.testing.assert_allclose(st.normals(slots[:1]), [[0, np.sqrt(0.5), np.sqrt(0.5)]], atol=1e-6)
    assert not st.normals(slots[2:]).any()  # only unknown normals: none
    st.rebuild(st.occupied(), 1 << 10)
    np.testing.assert_allclose(st.normals(st.find(np.array([5]))), [[0, np.sqrt(0.5), np.sqrt(0.5)]], atol=1e-6)


def floor_frame(t: float, index: int) -> Frame:
    """A floor 1 m below the camera (camera frame y = +1), seen out to 4 m; no return above the horizon."""
    H, W = INTR.height, INTR.width
    v = np.arange(H, dtype=np.float32)[:, None]
    gy = (v - INTR.cy) / INTR.fy
    depth = np.where(gy > 0.25, 1.0 / np.maximum(gy, 1e-6), 0.0) * np.ones((1, W), np.float32)
    color = np.full((H, W, 3), 120, np.uint8)
    return Frame(color=color, depth=depth.astype(np.float32), intrinsics=INTR, timestamp=t, index=index)


def stare_at_floor(head, target, backface: float, core: float = 0.0) -> ThermalMap:
    cfg = Config()
    cfg.thermal.occlusion_backface = backface
    cfg.thermal.occlusion_backface_core = core
    cfg.thermal.occlusion_margin = 1.0  # the segment test stops short of the floor: only the back-face test is left
    cfg.thermal.subject_mask, cfg.thermal.body_radius = "column", 0.0  # no subject mask
    m = ThermalMap(cfg.thermal, cfg.camera)
    T = head_looking_at(head, target)
    for i in range(31):
        m.update(floor_frame(i / 30, i), T, t=i / 30)
    return m


def heated_after_stare(head, target, backface: float) -> int:
    return len(stare_at_floor(head, target, backface).voxels()[1])


@pytest.mark.parametrize("backface", [0.0, -1.0])
def test_a_head_above_the_floor_heats_it_either_way(backface):
    assert heated_after_stare([0, 0.2, 2.0], [0, 1.0, 2.6], backface) > 20


def test_a_head_under_the_floor_sees_its_back_face_and_heats_nothing_with_the_test_on():
    # the camera sees the floor's upper face; from below, that face points away from the head
    assert heated_after_stare([0, 1.6, 2.0], [0, 1.0, 2.6], -1.0) > 20  # off: x-ray heat through the floor
    assert heated_after_stare([0, 1.6, 2.0], [0, 1.0, 2.6], 0.0) == 0


def test_the_gaze_core_keeps_the_fixated_objects_far_side():
    head, target = np.array([0, 1.6, 2.0]), np.array([0, 1.0, 2.6])
    pts, heat, _ = stare_at_floor(head, target, 0.0, core=0.1).voxels()
    g = (target - head) / np.linalg.norm(target - head)
    rel = pts - head
    r = np.sqrt(np.maximum(np.einsum("ij,ij->i", rel, rel) - (rel @ g) ** 2, 0))
    assert len(heat) > 3 and r.max() <= 0.1 + 1e-6  # heat only within the core, none in the periphery
