"""The thermal map on hand-made frames whose answer is known: a wall, a box, a board, a head at a known pose."""

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.geometry import make_T
from hpt4m.thermal import ThermalMap, VoxelStore, envelope_weights, first_surface, point_keys
from hpt4m.types import Frame
from .thermal_scenes import INTR, head_looking_at, pixel_point, wall_frame

HEAD = np.array([-0.8, -0.2, 1.5])
TARGET = pixel_point(320, 240, 3.0)


def make_map(**over) -> ThermalMap:
    cfg = Config()
    for k, v in over.items():
        setattr(cfg.thermal, k, v)
    return ThermalMap(cfg.thermal, cfg.camera)


def heat_at(m: ThermalMap, p) -> float:
    idx = m.store.find(point_keys(np.asarray(p)[None], m.store.voxel_size))
    return float(m.store.heat[idx[0]]) if idx[0] >= 0 else -1.0


def weight_at(m: ThermalMap, p, T) -> float:
    """Envelope weight of the voxel holding p (its mean observed point is up to a voxel off the gaze line)."""
    c = m.store.points(m.store.find(point_keys(np.asarray(p)[None], m.store.voxel_size)))
    _, w = envelope_weights(c, T[:3, 3], T[:3, 0], diameter=m.cfg.envelope_diameter, max_range=m.cfg.max_range,
                            rim_weight=m.cfg.rim_weight, falloff_power=m.cfg.falloff_power)
    return float(w[0])


def stare(m, seconds, fps, T, *, t0=0.0, frame=None):
    frame = frame or wall_frame()
    n = int(round(seconds * fps))
    for i in range(n + 1):
        u = m.update(frame, T, t=t0 + i / fps)
    return u


@pytest.mark.parametrize("periphery_cooling", [False, True])
def test_stare_heats_to_full_in_about_three_seconds(periphery_cooling):
    m = make_map(periphery_cooling=periphery_cooling)
    T = head_looking_at(HEAD, TARGET)
    stare(m, 1.5, 30, T)
    w = weight_at(m, TARGET, T)
    if periphery_cooling:  # dh/dt = heat_rate * w - cool_rate * (1 - w) * h from h = 0
        k = 0.34 * (1 - w)
        expected = 0.34 * w / k * (1 - np.exp(-k * 1.5))
    else:
        expected = 0.34 * 1.5 * w  # heat_rate * w * t
    assert heat_at(m, TARGET) == pytest.approx(expected, abs=1e-3)
    stare(m, 2.0, 30, T, t0=1.5 + 1 / 30)
    assert heat_at(m, TARGET) > 0.99


def test_periphery_cooling_settles_the_rim_low_and_keeps_the_centre_line_at_three_seconds():
    T = head_looking_at(HEAD, TARGET)
    d = T[:3, 0]
    # the centre line: exactly heat_rate * t, full after 1 / heat_rate s, either way
    on = make_map(periphery_cooling=True, falloff="flat", falloff_core=0.1)
    stare(on, 1.5, 30, T)
    assert heat_at(on, TARGET) == pytest.approx(0.34 * 1.5, abs=1e-3)
    stare(on, 1.6, 30, T, t0=1.5 + 1 / 30)
    assert heat_at(on, TARGET) > 0.99
    # near the rim: saturates after a long dwell without it, settles at heat_rate * w / (cool_rate * (1 - w)) with it
    side = np.cross(d, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    rim = TARGET + side * 0.2 / abs(side @ np.array([1.0, 0, 0]) or 1)
    rim[2] = 3.0
    off, on = make_map(periphery_cooling=False), make_map(periphery_cooling=True)
    stare(off, 20.0, 15, T)
    stare(on, 20.0, 15, T)
    w = weight_at(on, rim, T)
    assert 0 < w < 0.4
    assert heat_at(off, rim) == 1.0
    assert heat_at(on, rim) == pytest.approx(w / (1 - w), abs=0.02)
    assert heat_at(on, TARGET) == 1.0


def test_heating_is_time_based_not_frame_based():
    T = head_looking_at(HEAD, TARGET)
    # a fixed sampling grid: with jitter each rate would see other pixels, and the voxel's mean point would differ
    a, b = make_map(sample_jitter=False), make_map(sample_jitter=False)
    stare(a, 1.0, 30, T)
    stare(b, 1.0, 15, T)
    assert heat_at(a, TARGET) == pytest.approx(heat_at(b, TARGET), abs=1e-4)


def test_centre_heats_faster_than_rim_and_outside_stays_cold():
    m = make_map()
    T = head_looking_at(HEAD, TARGET)
    stare(m, 1.0, 30, T)
    d = T[:3, 0]
    side = np.cross(d, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    # points on the wall about 0.2 m (rim is 0.25) and 0.5 m from the gaze line
    rim = TARGET + side * 0.2 / abs(side @ np.array([1.0, 0, 0]) or 1)
    rim[2] = 3.0
    far = TARGET + np.array([0.6, 0.0, 0.0])
    assert 0 < heat_at(m, rim) < heat_at(m, TARGET)
    assert heat_at(m, far) == 0.0


def test_cools_after_gaze_leaves_and_clamps_at_zero():
    m = make_map()
    T = head_looking_at(HEAD, TARGET)
    stare(m, 2.0, 30, T)
    h0 = heat_at(m, TARGET)
    away = head_looking_at(HEAD, HEAD + np.array([-1.0, 0.0, -1.0]))  # looking back past the camera
    stare(m, 1.0, 30, away, t0=2.0 + 1 / 30)
    assert heat_at(m, TARGET) == pytest.approx(h0 - 0.34 * (1.0 + 1 / 30), abs=0.02)
    stare(m, 5.0, 30, away, t0=4.0)
    assert heat_at(m, TARGET) == 0.0


def test_only_points_in_front_of_the_head_heat():
    m = make_map()
    # head between camera and wall, looking back at the camera: the wall is behind the head
    T = head_looking_at(np.array([0.0, 0.0, 2.0]), np.array([0.0, 0.0, 0.0]))
    stare(m, 1.0, 30, T)
    assert m.store.heat.max() == 0.0


def test_no_pose_only_cools():
    m = make_map()
    T = head_looking_at(HEAD, TARGET)
    stare(m, 1.0, 30, T)
    h0 = m.store.heat.copy()
    u = m.update(wall_frame(), None, t=1.0 + 0.1)
    assert u.n_envelope == 0
    assert np.allclose(m.store.heat, np.maximum(h0 - 0.34 * 0.1, 0), atol=1e-5)


def test_huge_dt_after_a_pause_is_clamped():
    m = make_map(periphery_cooling=False)  # the linear law: heat = heat_rate * w * dt
    T = head_looking_at(HEAD, TARGET)
    m.update(wall_frame(), T, t=0.0)
    u = m.update(wall_frame(), T, t=3600.0)
    assert u.dt == pytest.approx(m.cfg.max_dt)
    assert heat_at(m, TARGET) == pytest.approx(0.34 * m.cfg.max_dt * weight_at(m, TARGET, T), abs=1e-4)
    u = m.update(wall_frame(), T, t=10.0)  # clock went backwards: nothing happens
    assert u.dt == 0.0


def test_nan_and_zero_depth_and_an_empty_frame():
    m = make_map()
    T = head_looking_at(HEAD, TARGET)
    f = wall_frame()
    f.depth[:100] = np.nan
    f.depth[100:200] = 0.0
    f.depth[200:210] = np.inf
    for k in range(10):
        u = m.update(f, T, t=k / 30)
        assert np.all(np.isfinite(u.points_world)) and len(u.points_world) > 0
    assert m.rois_at(100)  # the valid rows heated
    empty = Frame(color=np.zeros((480, 640, 3), np.uint8), depth=np.zeros((480, 640), np.float32),
                  intrinsics=INTR, timestamp=1.5, index=10)
    u = m.update(empty, T, t=1.5)  # past live_time: no voxel counts as still present
    assert len(u.points_world) == 0 and u.n_envelope == 0
    rois = m.rois_at(100)  # the map keeps its heat through a frame with no return at all
    assert rois and all(r.mask.shape == (r.box[3] - r.box[1], r.box[2] - r.box[0]) for r in rois)
    assert m.update(f, np.full((4, 4), np.nan), t=1.6).n_envelope == 0  # a broken pose counts as none


def test_heat_stays_on_the_object_when_someone_walks_in_front():
    m = make_map()
    box = (280, 200, 360, 280, 2.5)
    target = pixel_point(320, 240, 2.5)
    T = head_looking_at(HEAD, target)
    stare(m, 3.5, 30, T, frame=wall_frame(box=box))
    assert heat_at(m, target) > 0.99
    # a person (depth 1.2 m) now hides the box from the camera; the pose is lost meanwhile
    f = wall_frame(box=box)
    f.depth[150:330, 250:390] = 1.2
    u = m.update(f, None, t=3.5 + 0.1)
    assert heat_at(m, target) > 0.9  # still on the box
    person = (u.points_world[:, 2] < 1.5)
    assert person.any() and u.point_heat[person].max() == 0.0  # the person's points are cold


def test_camera_pose_per_frame_keeps_one_world_map():
    m = make_map(periphery_cooling=False)  # the linear law: + heat_rate * w * t on the same voxel
    T = head_looking_at(HEAD, TARGET)
    stare(m, 1.0, 30, T)
    n0, h0 = len(m), heat_at(m, TARGET)
    # the camera moved back 0.5 m: the wall now reads 3.5 m; the head pose is given in the new camera frame
    T_world_camera = make_T(np.eye(3), [0.0, 0.0, -0.5])
    f = wall_frame(wall_z=3.5)
    f.T_world_camera = T_world_camera
    T_new = T.copy()
    T_new[2, 3] += 0.5
    for i in range(10):
        f.timestamp = 1.0 + (i + 1) / 30
        m.update(f, T_new)
    assert heat_at(m, TARGET) == pytest.approx(h0 + 0.34 * 10 / 30 * weight_at(m, TARGET, T), abs=2e-3)  # same voxel
    assert len(m) < n0 * 1.6  # mostly the same voxels (the wider view adds a border)


def test_modes_accumulated_and_instant():
    T = head_looking_at(HEAD, TARGET)
    away = head_looking_at(HEAD, TARGET + np.array([1.2, 0.0, 0.0]))
    acc, ins = make_map(mode="accumulated"), make_map(mode="instant")
    for m in (acc, ins):
        stare(m, 0.2, 30, T)
        assert heat_at(m, TARGET) == 1.0  # no gradient, no build-up
        stare(m, 0.5, 30, away, t0=0.3)
    assert heat_at(acc, TARGET) == 1.0  # visited stays visited
    assert heat_at(ins, TARGET) == 0.0  # only the current envelope
    assert heat_at(ins, TARGET + np.array([1.2, 0.0, 0.0])) == 1.0
    # switched at run time: thermal mode now cools the accumulated map
    acc.cfg.mode = "thermal"
    stare(acc, 1.0, 30, away, t0=0.8 + 1 / 30)
    assert heat_at(acc, TARGET) == pytest.approx(1 - 0.34 * 1.0, abs=0.02)


def test_head_motion_weighting_scales_heat_down_while_turning_fast():
    def run(weighting, speed_deg):
        m = make_map(motion_weighting=weighting, envelope_diameter=3.0)
        for i in range(31):
            a = np.radians(speed_deg * i / 30) * 0.01 * (1 if i % 2 else -1) + np.radians(speed_deg) / 30 * i * 0
            # oscillate the yaw fast (speed_deg/s) around the target so the envelope stays on it
            yaw = np.radians(speed_deg / 30) * (i % 2)
            d = TARGET - HEAD
            c, s = np.cos(yaw), np.sin(yaw)
            d = np.array([c * d[0] + s * d[2], d[1], -s * d[0] + c * d[2]])
            u = m.update(wall_frame(), head_looking_at(HEAD, HEAD + d), t=i / 30)
        return heat_at(m, TARGET), u

    h_still, _ = run(True, 0.0)
    h_fast, u = run(True, 300.0)
    h_fast_off, _ = run(False, 300.0)
    assert u.head_speed_deg > 200 and u.motion_factor == 0.0
    assert h_fast < 0.2 * h_still
    assert h_fast_off > 0.8 * h_still


def test_subject_body_points_get_no_heat_and_stay_out_of_the_map():
    m = make_map()
    # the subject's head and torso appear as a near patch around the head position
    f = wall_frame()
    head = pixel_point(320, 200, 1.5)
    f.depth[150:480, 280:360] = 1.5
    T = head_looking_at(head, head + np.array([0.0, 0.5, 1.0]))  # looking down-forward, past his own chest
    u = m.update(f, T, t=0.0)
    assert u.n_body > 0
    assert not np.any(np.abs(u.points_world[:, 2] - 1.5) < 0.01)


def test_a_person_crossing_the_gaze_leaves_no_heat_behind_and_the_object_keeps_its_own():
    m = make_map()
    box = (280, 200, 360, 280, 2.5)
    target = pixel_point(320, 240, 2.5)
    T = head_looking_at(HEAD, target)
    u = stare(m, 3.5, 30, T, frame=wall_frame(box=box))
    assert heat_at(m, target) > 0.99
    # someone walks through the gaze at 1.9 m (between head and box, and between camera and box) for 1 s
    t = 3.5
    for i in range(30):
        t += 1 / 30
        f = wall_frame(box=box)
        f.depth[150:330, 230 + 4 * i : 300 + 4 * i] = 1.9
        u = m.update(f, T, t=t)
    # while he stands in the subject's line of sight the box cools (the camera still sees it: tested, blocked); once
    # he hides it from the camera too it is held, not moved to the person
    assert heat_at(m, target) > 0.75
    for i in range(15):  # the person has gone: the camera sees through the voxels he occupied
        t += 1 / 30
        u = m.update(wall_frame(box=box), T, t=t)
    centres, heat, _ = m.voxels()
    assert heat_at(m, target) > 0.9
    assert not np.any((centres[:, 2] < 2.2) & (heat > 0))  # no heat left floating where he walked
    rois = m.rois_at(25.0)
    assert rois and abs(rois[0].centroid_world[2] - 2.5) < 0.05


def test_gaussian_falloff_has_a_narrow_core_and_the_rim_floor():
    o, d = np.zeros(3), np.array([0.0, 0.0, 1.0])
    r = np.array([0.0, 0.05, 0.1, 0.2, 0.249, 0.3])
    pts = np.stack([r, np.zeros_like(r), np.full_like(r, 2.0)], 1)
    inside, w = envelope_weights(pts, o, d, diameter=0.5, max_range=4.0, rim_weight=0.2, falloff="gaussian", falloff_width=0.05)
    assert inside.tolist() == [True] * 5 + [False]
    assert w[0] == pytest.approx(1.0) and w[1] == pytest.approx(0.2 + 0.8 * np.exp(-0.5), abs=1e-4)
    assert np.all(np.diff(w[:5]) < 0) and w[4] == pytest.approx(0.2, abs=1e-3) and w[5] == 0.0
    _, wp = envelope_weights(pts, o, d, diameter=0.5, max_range=4.0, rim_weight=0.2, falloff_power=1.0)
    assert wp[2] == pytest.approx(0.2 + 0.8 * 0.6, abs=1e-4)  # linear power profile


def test_voxel_store_finds_what_it_stored_across_growth_and_rebuilds():
    rng = np.random.default_rng(1)
    st = VoxelStore(0.03, capacity=16)
    truth = {}
    for step in range(6):
        keys = point_keys(rng.normal(0, 1.0, (3000, 3)), 0.03)  # repeats and re-observations
        slots, _ = st.integrate(keys, np.full((len(keys), 3), step, np.uint8), float(step))
        assert np.array_equal(st.keys[slots], keys)
        truth.update({int(k): step for k in keys})
    assert len(st) == len(truth) and 2 * len(st) <= st.capacity
    probe = np.array(list(truth), dtype=np.int64)
    found = st.find(probe)
    assert np.all(found >= 0) and np.array_equal(st.last_seen[found], [truth[int(k)] for k in probe])
    absent = point_keys(rng.normal(0, 1.0, (500, 3)) + 100.0, 0.03)
    assert np.all(st.find(absent) == -1)
    recent = st.last_seen[found] >= 4
    st.rebuild(found[recent])
    assert len(st) == recent.sum() and np.all(st.find(probe[recent]) >= 0) and np.all(st.find(probe[~recent]) == -1)


def test_first_surface_hides_the_floor_under_a_table_top_and_keeps_the_top():
    eye = np.array([0.0, 0.0, 1.6])
    xs, ys = np.meshgrid(np.arange(1.0, 1.6, 0.03), np.arange(-0.3, 0.3, 0.03))
    top = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.75)], 1)
    fx, fy = np.meshgrid(np.arange(1.5, 3.2, 0.03), np.arange(-0.3, 0.3, 0.03))
    floor = np.stack([fx.ravel(), fy.ravel(), np.zeros(fx.size)], 1)
    gaze = np.array([1.3, 0.0, 0.75]) - eye
    vis = first_surface(eye, gaze, np.concatenate([top, floor]), voxel_size=0.03, thickness=0.06)
    assert vis[: len(top)].all()
    floor_vis = vis[len(top):]
    # the ray to a floor point at x crosses the table plane (z = 0.75) at x * 0.85 / 1.6: over the table
    # (x 1.0..1.57) the point is hidden, short of the table's near edge it is seen
    cross = floor[:, 0] * 0.85 / 1.6
    under = (cross >= 1.0 + 0.03) & (cross <= 1.57 - 0.03)
    assert under.sum() > 100 and not floor_vis[under].any()
    assert floor_vis[cross < 1.0 - 0.06].all()


def test_jittered_sampling_brings_a_thin_object_into_the_map():
    f = wall_frame()
    f.depth[:, 322] = 2.0  # one pixel column, nearer than the wall: the stride-4 grid of phase 0 misses it
    T = head_looking_at(HEAD, pixel_point(322, 240, 2.0))
    still = make_map(sample_jitter=False)
    moving = make_map()
    for m in (still, moving):
        stare(m, 1.0, 30, T, frame=f)
    near = lambda m: int(np.sum(m.voxels(min_heat=-1)[0][:, 2] < 2.2))
    assert near(still) == 0 and near(moving) > 0
    assert moving.voxels()[1][moving.voxels()[0][:, 2] < 2.2].max() > 0.2  # and it heats like the wall does



def _walk_in_and_stare(m, targets, *, box, person=(250, 460)):
    """A static scene -- a wall at 4.5 m, optionally a box face -- seen empty, then the subject (a blob at 1.8 m,
    u in `person`, head at its top) walks in from the left and, standing, stares 2 s at each target (pixels on the
    wall) in turn. Returns each target's heat after its stare and his head (camera frame)."""
    def frame(right=None):
        f = wall_frame(wall_z=4.5, box=box)
        if right is not None:
            f.depth[120:480, max(right - (person[1] - person[0]), 0) : right] = 1.8
        return f

    t = 0.0
    for _ in range(20):  # the empty scene: the camera sees the background at every pixel of every sampling phase
        m.update(frame(), None, t=t)
        t += 1 / 30
    w = person[1] - person[0]
    for right in range(w // 2, person[1], 10):  # tracked as he walks in, looking up at the top of the wall
        h = pixel_point(right - w / 2, 150, 1.8) + np.array([0.0, 0.0, 0.15])  # his face, behind his front
        m.update(frame(right), head_looking_at(h, pixel_point(right - w / 2, 10, 4.5)), t=t)
        t += 1 / 30
    head = pixel_point((person[0] + person[1]) / 2, 150, 1.8) + np.array([0.0, 0.0, 0.15])
    heat = []
    for px in targets:
        target = pixel_point(*px, 4.5)
        T = head_looking_at(head, target)
        u = stare(m, 2.0, 30, T, t0=t, frame=frame(person[1]))
        assert u.n_body > 0
        heat.append(heat_at(m, target))
        t += 2.0 + 1 / 30
        away = head_looking_at(head, pixel_point((person[0] + person[1]) / 2, 10, 4.5))
        for _ in range(150):  # he looks up at the top of the wall for a while: the target cools
            m.update(frame(person[1]), away, t=t)
            t += 1 / 30
    return heat, head


@pytest.mark.parametrize("background", [True, False])
def test_a_static_camera_remembers_what_it_saw_behind_the_subject_once_he_stands_in_front(background):
    # both lines of sight pass behind his body in the image, beyond occlusion_body_reach from his head; the box
    # face (3.0 m) that hides the second target from him was seen before he stepped in front of it
    open_px, hidden_px = (225, 300), (470, 300)
    box = (395, 215, 450, 280, 3.0)
    m = make_map(occlusion_background=background, max_range=4.0)
    (h_open, h_hidden), head = _walk_in_and_stare(m, [open_px, hidden_px], box=box)
    assert np.linalg.norm(pixel_point(*open_px, 4.5) - head) > m.cfg.occlusion_body_reach + 1.0
    assert h_hidden == 0.0  # behind the box seen earlier: cold
    if background:
        assert h_open > 0.5  # through space the camera saw before he stood in front of it
    else:
        assert h_open == 0.0  # the reach rule alone blocks it


def test_the_remembered_background_is_what_blocks_and_a_moved_camera_forgets_it():
    # without the box the second target heats: the box (seen only before) is what kept it cold above
    m = make_map(max_range=4.0)
    (h_open, h_hidden), _ = _walk_in_and_stare(m, [(225, 300), (470, 300)], box=None)
    assert h_open > 0.5 and h_hidden > 0.5
    # a camera that moves between frames has no background: the reach rule applies again
    m = make_map(max_range=4.0)
    orig = m.camera_pose
    n = [0]

    def jittered(frame):
        n[0] += 1
        return make_T(np.eye(3), np.array([0.0, 0.0, 1e-4 * (n[0] % 2)])) @ orig(frame)

    m.camera_pose = jittered
    (h_open,), _ = _walk_in_and_stare(m, [(225, 300)], box=None)
    assert h_open == 0.0


def test_the_attended_roi_is_the_cluster_heated_now_not_the_hottest():
    from hpt4m.thermal.slicing import attended

    depth = np.full((480, 640), 3.0, dtype=np.float32)
    depth[200:260, 100:160] = 2.0
    depth[200:260, 480:540] = 2.0
    frame = Frame(color=np.full((480, 640, 3), 128, np.uint8), depth=depth, intrinsics=INTR, timestamp=0.0, index=0)
    head = np.array([0.0, -0.2, 0.5])
    a, b = pixel_point(130, 230, 2.0), pixel_point(510, 230, 2.0)
    m = make_map(envelope_diameter=0.3)
    stare(m, 3.0, 30, head_looking_at(head, a), frame=frame)
    stare(m, 0.5, 30, head_looking_at(head, b), t0=3.1, frame=frame)
    rois = m.slice_view().cut(100.0)
    assert len(rois) >= 2
    assert np.linalg.norm(rois[0].centroid_world - a) < 0.2  # the old look is still the hottest cluster
    cur = attended(rois)
    assert np.linalg.norm(cur.centroid_world - b) < 0.2 and cur.attention > 0 and rois[0].attention == 0
    assert attended([]) is None


def test_a_voxel_is_seen_through_only_when_its_whole_footprint_measures_farther():
    """The rule that clears a voxel something has left: every full-resolution pixel of its footprint measures a
    surface at least free_margin behind it. A no-return, NaN or nearer pixel anywhere in the footprint keeps it,
    and so does a footprint that leaves the image."""
    m = make_map()
    depth = np.full((INTR.height, INTR.width), 3.0, np.float32)
    uvs = [(320, 240), (100, 100), (400, 300), (500, 120), (200, 400), (1, 240)]
    centres = np.array([pixel_point(u, v, 2.0) for u, v in uvs])
    depth[102, 98] = 0.0  # a no-return inside the second voxel's footprint
    depth[297, 403] = np.nan  # a NaN in the third's
    depth[123, 500] = 2.05  # a nearer surface in the fourth's (within free_margin)
    depth[400, 200] = 1.0  # the fifth voxel's own pixel: something in front of it
    gone = m._seen_through(centres, np.eye(4), depth, INTR)
    assert gone.tolist() == [True, False, False, False, False, False]
    depth[123, 500] = 3.0
    depth[400, 200] = 3.0
    assert m._seen_through(centres, np.eye(4), depth, INTR).tolist() == [True, False, False, True, True, False]
