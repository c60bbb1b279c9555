"""The renderer's static pass: a moving camera meets the room's slabs by arithmetic where no other part can be hit,
and renders what a full cast renders, to float rounding."""

import numpy as np
import pytest

from hpt4m.geometry import look_at_R, make_T
from hpt4m.sim import Simulator, load_scene
from hpt4m.sim.render import RenderCamera, World, camera_pose
from hpt4m.types import OWNER_NONE, Intrinsics


def _views(world, T, intr):
    return RenderCamera(world, T, intr), RenderCamera(world, T, intr, shell_analytic=True)


def _camera(position, look_at):
    """T_world_camera (OpenCV axes) at `position` looking at `look_at`, as camera_pose builds it."""
    Rh = look_at_R(np.asarray(look_at, float) - np.asarray(position, float))
    return make_T(np.stack([-Rh[:, 1], -Rh[:, 2], Rh[:, 0]], axis=1), np.asarray(position, float))


@pytest.mark.parametrize("name", ["search-room-moving", "clustered-moving"])
def test_the_slabs_by_arithmetic_render_what_the_cast_renders(name):
    scene = load_scene(name)
    world, intr = World(scene), Intrinsics.from_fov(320, 240, scene.camera.hfov_deg, scene.camera.vfov_deg)
    for t in (0.5, 17.0, 39.0):
        full, fast = _views(world, camera_pose(scene, t), intr)
        assert 0.0 < fast.cast_share < 0.1 and full.cast_share == 1.0  # only the rays that may meet an object are cast
        np.testing.assert_array_equal(fast.s_row, full.s_row)  # the same surface under every pixel
        np.testing.assert_array_equal(fast.s_owner, full.s_owner)
        assert np.isfinite(fast.s_t).all()  # inside a closed room every ray meets something
        # float32 rounding, which a box face seen at a grazing angle magnifies (Embree's t against a division)
        np.testing.assert_allclose(fast.s_t, full.s_t, rtol=1e-5, atol=0)
        np.testing.assert_allclose(fast.s_rad, full.s_rad, rtol=0, atol=1e-6)
        np.testing.assert_allclose(fast.s_cos, full.s_cos, rtol=0, atol=1e-6)
        assert not np.array_equal(fast.s_t, full.s_t)  # the arithmetic did run (a division rounds unlike Embree)


def test_a_ray_along_two_walls_meets_the_far_wall():
    """The optical axis parallel to the floor and the side walls (two direction components exactly 0) meets the
    x = X wall at X - x0."""
    scene = load_scene("search-room-moving")
    world = World(scene)
    X, Y, Z = scene.room.size
    o = np.array([1.0, Y / 2, 2.3])  # above the window (a lamp on that wall)
    full, fast = _views(world, _camera(o, [X, Y / 2, 2.3]), Intrinsics.from_fov(161, 121, 58.0))
    centre = 60 * 161 + 80
    assert fast.dirs[centre, 1] == 0 and fast.dirs[centre, 2] == 0
    assert fast.s_row[centre] == full.s_row[centre] == 3  # room_parts' wall at x = X
    assert fast.s_t[centre] == pytest.approx(X - o[0], rel=1e-6) and fast.s_t[centre] == pytest.approx(full.s_t[centre], rel=1e-6)


def _top_of(scene, name):
    f = next(f for f in scene.furniture if f.name == name)
    return np.array([f.position[0], f.position[1], f.size[2]])


def test_outside_the_room_inside_a_box_or_at_an_object_every_ray_is_cast():
    """The arithmetic holds only from inside the room's interior box and outside every solid box, with every cast
    part's box ahead of the image plane: otherwise every ray is cast, and the view is the full cast's bit for bit."""
    scene = load_scene("search-room-moving")
    world, intr = World(scene), Intrinsics.from_fov(160, 120, 58.0)
    X, Y, Z = scene.room.size
    box = next(f for f in scene.furniture if f.name == "storage_box")
    bottle = np.asarray(next(o for o in scene.objects if o.name == "bottle_1").position)
    for T in (_camera([-1.0, Y / 2, 1.5], [X / 2, Y / 2, 1.0]),  # behind the x = 0 wall, looking in
              _camera(np.asarray(box.position) + [0.0, 0.0, 0.5], [X / 2, Y / 2, 1.0]),  # inside the storage box
              _camera(bottle + [-0.06, 0.0, 0.1], bottle + [1.0, 0.0, 0.1])):  # 6 cm from the bottle's axis
        full, fast = _views(world, T, intr)
        assert fast.cast_share == 1.0
        for a, b in ((fast.s_t, full.s_t), (fast.s_rad, full.s_rad), (fast.s_row, full.s_row), (fast.s_cos, full.s_cos)):
            np.testing.assert_array_equal(a, b)


def test_a_table_top_by_arithmetic():
    """Seen from above, the table top (a solid box, met by arithmetic) is where the geometry says: t = height above
    it / the ray's downward component; 3 cm above it (its box reaching the image plane) every ray is still tested
    and the view is the cast's to rounding."""
    scene = load_scene("search-room-moving")
    world = World(scene)
    top = _top_of(scene, "table_c")
    # the solid box whose top face is the table top: centred over the table, its top at the table's height
    row = next(r for r, c, A, h in world.solid_boxes if np.allclose(c[:2], top[:2]) and np.isclose(c[2] + np.abs(A[2]) @ h, top[2]))
    intr = Intrinsics.from_fov(161, 121, 58.0)
    o = top + [0.05, 0.02, 0.8]
    full, fast = _views(world, _camera(o, top + [0.1, 0.0, 0.0]), intr)
    centre = 60 * 161 + 80
    assert fast.cast_share < 0.1 and fast.s_row[centre] == full.s_row[centre] == row
    d = fast.dirs[centre].astype(np.float64)
    assert fast.s_t[centre] == pytest.approx(0.8 / -d[2], rel=1e-5)
    for T in (_camera(o, top + [0.1, 0.0, 0.0]), _camera(top + [0.0, 0.0, 0.03], top + [1.0, 0.3, 0.0])):
        full, fast = _views(world, T, intr)
        assert fast.cast_share < 1.0
        np.testing.assert_array_equal(fast.s_row, full.s_row)
        np.testing.assert_allclose(fast.s_t, full.s_t, rtol=1e-5, atol=0)
        np.testing.assert_allclose(fast.s_rad, full.s_rad, rtol=0, atol=1e-6)


def test_a_still_camera_casts_every_ray_and_a_moving_one_culls():
    still = Simulator(load_scene("search-room"), width=160, height=120)
    moving = Simulator(load_scene("search-room-moving"), width=160, height=120)
    for i in (0, 3):
        still.frame(i)
        moving.frame(i)
    assert still.view.cast_share == 1.0  # cast once, as before: its frames are unchanged
    assert moving.view.cast_share < 0.1
    f = moving.frame(4)
    full = RenderCamera(moving.world, f.T_world_camera, moving.intrinsics).render(moving.states(f.timestamp),
                                                                                moving.world.lamp_states(f.timestamp))
    np.testing.assert_array_equal(f.truth.pixel_owner, full.owner)
    assert (full.owner != OWNER_NONE).any()


@pytest.mark.parametrize("name", ["search-room-moving", "clustered-moving"])
def test_no_part_is_lost_from_any_viewpoint(name):
    """Cameras anywhere in the room, looking anywhere (24 seeded poses, some among the furniture): the cull never
    leaves a part's pixel to the slabs."""
    scene = load_scene(name)
    world, intr = World(scene), Intrinsics.from_fov(160, 120, 70.0)
    size = np.asarray(scene.room.size)
    rng = np.random.default_rng(7)
    culled = 0
    for _ in range(24):
        o = rng.uniform(0.05, 0.95, 3) * size
        full, fast = _views(world, _camera(o, o + rng.normal(size=3)), intr)
        np.testing.assert_array_equal(fast.s_row, full.s_row)
        np.testing.assert_allclose(fast.s_t, full.s_t, rtol=1e-5, atol=0)
        culled += fast.cast_share < 1.0
    assert culled >= 12  # most poses do take the arithmetic


def test_a_ray_into_a_corner_of_the_room_is_cast():
    """The optical axis aimed at the edge between the floor and the x = 0 wall (nothing else on the way): the two
    planes' distances are equal to rounding, so the arithmetic leaves that pixel to the cast."""
    scene = load_scene("search-room-moving")
    world = World(scene)
    X, Y, Z = scene.room.size
    full, fast = _views(world, _camera([4.0, Y / 2, 1.4], [0.0, Y / 2, 0.0]), Intrinsics.from_fov(161, 121, 58.0))
    centre = 60 * 161 + 80
    assert fast.cast_share < 0.1 and fast.cast_mask[centre] and not fast.cast_mask[centre - 5 * 161]
    assert full.s_row[centre] in (0, 2)  # the floor or the x = 0 wall: the cast's own pick
    np.testing.assert_array_equal(fast.s_row, full.s_row)
