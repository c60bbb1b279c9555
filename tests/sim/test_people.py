"""Several people in a scene (issue 24): the subjects schema, rendering with a pixel code per person, truth per
person, and the one-subject scenes rendering exactly as before."""

import hashlib

import numpy as np
import pytest

from hpt4m.sim import Simulator, load_scene

# sha256 of frame k's colour, depth, pixel_owner and truth (head pose, gaze point, looked-at and gazed objects,
# helmet and object visibility), computed from the code at e42e578 (before several people) on this machine's numpy:
# a one-subject scene must render bit for bit as it did. search-room-moving's digest is the one since its camera meets
# the room's slabs and furniture boxes by arithmetic (RenderCamera(shell_analytic=True)): its depth and shading moved
# at float rounding (tests/sim/test_render.py holds it to the full cast), which moves a few sensor depth steps and
# colour levels; was 7441bfee...
LEGACY = [
    ("face-sweep", 45, "82daf9dbd110c1edd0b52c142e6c6a5456f47bb078fe7b9ad48b58f30a103e28"),
    ("search-room", 200, "ad0366430e45c5a2b1dd1112f86e010d72e6c6b81963dc9fb9091c7a05efb63b"),
    ("face-poster", 30, "7264445d93cfdb7eb0498b37155ad583608b5a9a8d1255e299d7e0534df9921b"),
    ("search-room-moving", 100, "5bdd58b83c8618a0adef60a37a611a843e3389271ec0d20b61bfcfdd8088d3ca"),
]


def _frame_hash(f) -> str:
    h = hashlib.sha256()
    tr = f.truth
    for a in (f.color, f.depth, tr.pixel_owner, tr.T_camera_head, tr.gaze_point):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr((tr.looking_at, tr.gaze_object, tr.helmet_visible,
                   [(o.name, o.visible_from_head, o.visible_from_camera) for o in tr.objects])).encode())
    return h.hexdigest()


@pytest.mark.parametrize("name,k,digest", LEGACY, ids=[c[0] for c in LEGACY])
def test_one_subject_scenes_render_as_before(name, k, digest):
    assert _frame_hash(Simulator(load_scene(name)).frame(k)) == digest


# --- two people: pixel codes, occlusion, facing

from hpt4m.errors import SceneError  # noqa: E402
from hpt4m.sim.scene import parse_scene  # noqa: E402
from hpt4m.types import owner_body, owner_head, owner_person  # noqa: E402

W, H = 320, 240


def _duo(**over) -> dict:
    """a turns on the spot 2 m in front of the camera (facing it at t = 0, away at t = 4 s); b walks in from the
    side to stand right behind a (hidden) from 2.1 s to 8.6 s, looking at the cup behind him from 5.6 s, then walks on."""
    d = {
        "camera": {"position": [4.0, 2.0, 1.62], "look_at": [2.0, 2.0, 1.62]},
        "furniture": [{"name": "stand", "kind": "box", "position": [0.3, 2.0, 0.0], "size": [0.3, 0.3, 1.0]}],
        "objects": [{"name": "cup", "cls": "green_cup", "position": [0.3, 2.0, 1.0]}],
        "subjects": [
            {"name": "a", "head": "face", "head_height": 1.62,
             "trajectory": {"kind": "turn", "duration": 12.0, "position": [2.0, 2.0], "yaw_deg": 0.0, "period": 8.0,
                            "wobble_deg": 0.0}},
            {"name": "b", "head": "face", "face": {"texture": "biden"}, "head_height": 1.62,
             "body": {"shirt_color": [150, 40, 40]},
             "trajectory": {"kind": "search", "duration": 12.0, "position": [1.2, 3.0], "yaw_deg": 0.0, "walk_speed": 0.6,
                            "transition": 0.5, "wobble_deg": 0.0,
                            "waypoints": [{"position": [1.2, 2.0], "wait": 3.0, "look_at": "cup", "dwell": 3.0},
                                          {"position": [1.2, 0.8]}]}},
        ],
    }
    d.update(over)
    return d


@pytest.fixture(scope="module")
def duo():
    return Simulator(parse_scene(_duo()), width=W, height=H)


def _at(sim, t):
    return sim.frame(int(round(t * sim.fps)))


def test_two_people_have_their_own_pixel_codes_and_truth(duo):
    f = _at(duo, 0.0)
    own = f.truth.pixel_owner
    assert [p.name for p in f.truth.people] == ["a", "b"] and [p.index for p in f.truth.people] == [0, 1]
    for i in (0, 1):
        assert (own == owner_head(i)).sum() > 50 and (own == owner_body(i)).sum() > 200
    assert set(np.unique(owner_person(own))) == {-1, 0, 1}
    a, b = f.truth.people
    assert a.head_visible and a.face_visible and b.head_visible
    # person 0 is the top-level truth
    assert np.array_equal(a.T_camera_head, f.truth.T_camera_head) and f.truth.helmet_visible == a.head_visible
    # each head where its trajectory puts it: a 2.0 m ahead, b 2.8 m ahead and 1 m to the right (world +y: the camera looks along -x)
    assert np.allclose(a.T_camera_head[:3, 3], [0.0, 0.0, 2.0], atol=0.01)
    assert np.allclose(b.T_camera_head[:3, 3], [1.0, 0.0, 2.8], atol=0.02)


def test_a_person_behind_another_is_hidden_and_gazes_at_their_own_target(duo):
    f = _at(duo, 7.0)  # b stands behind a, looking at the cup behind him
    a, b = f.truth.people
    assert a.head_visible and not b.head_visible and not b.face_visible
    assert (f.truth.pixel_owner == owner_head(1)).sum() == 0
    assert b.looking_at == "cup" and b.gaze_object == "cup" and a.looking_at is None and a.gaze_object != "cup"
    assert np.linalg.norm(b.gaze_point - f.truth.objects[0].position_camera) < 0.1
    f = _at(duo, 11.5)  # b has walked on, out from behind a
    assert f.truth.people[1].head_visible and (f.truth.pixel_owner == owner_head(1)).sum() > 50


def test_face_visible_is_false_when_turned_away(duo):
    f = _at(duo, 4.0)  # a has turned 180 degrees: the back of the head to the camera
    a = f.truth.people[0]
    assert a.head_visible and not a.face_visible
    assert _at(duo, 8.0).truth.people[0].face_visible  # round again


def test_one_subject_scene_has_one_person_equal_to_the_top_level():
    f = Simulator(load_scene("face-sweep"), width=160, height=120).frame(10)
    (p,) = f.truth.people
    assert p.name == "subject" and p.index == 0 and p.head_visible == f.truth.helmet_visible and p.face_visible
    assert np.array_equal(p.T_camera_head, f.truth.T_camera_head) and np.array_equal(p.gaze_point, f.truth.gaze_point)


# --- the subjects schema


@pytest.mark.parametrize("over, words", [
    ({"subject": {"head": "face"}}, ["subject given beside subjects", "move subject"]),
    ({"trajectory": {"kind": "turn"}}, ["trajectory given beside subjects"]),
])
def test_subjects_beside_subject_or_trajectory_is_an_error(over, words):
    with pytest.raises(SceneError) as e:
        parse_scene(_duo(**over), where="duo.yaml")
    for w in ["duo.yaml"] + words:
        assert w in str(e.value)


def _bad(path: list, value) -> dict:
    d = _duo()
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


@pytest.mark.parametrize("path, value, words", [
    (["subjects", 1, "name"], "a", ["subjects[1].name", "duplicate person name 'a'", "subjects[0]"]),
    (["subjects", 1, "face", "texture"], "nobody", ["subjects[1].face.texture", "nobody", "obama"]),
    (["subjects", 1, "trajectory", "kind"], "dance", ["subjects[1].trajectory.kind", "dance"]),
    (["subjects", 1, "trajectory", "waypoints"], [{"position": [1.0, 2.0], "look_at": "vase"}],
     ["subjects[1].trajectory.waypoints[0].look_at", "vase", "cup"]),
    (["subjects", 1, "body", "shirt_color"], [1, 2], ["subjects[1].body.shirt_color", "3 numbers"]),
    (["subjects", 1, "hat"], True, ["subjects[1].hat", "unknown key"]),
    (["subjects", 1, "trajectory", "duration"], 20.0, ["subjects[1].trajectory.duration", "20.0 s", "12.0 s"]),
])
def test_bad_person_is_named_by_path(path, value, words):
    with pytest.raises(SceneError) as e:
        parse_scene(_bad(path, value), where="duo.yaml")
    for w in words:
        assert w in str(e.value)


def test_subjects_mirror_person_zero_into_subject_and_trajectory():
    s = parse_scene(_duo())
    assert s.subject is s.subjects[0] and s.trajectory is s.subjects[0].trajectory and s.duration == 12.0
    assert [p.name for p in s.people()] == ["a", "b"]
    legacy = load_scene("search-room")
    (p,) = legacy.people()
    assert p.name == "subject" and p.head == legacy.subject.head and p.trajectory is legacy.trajectory


# --- the shipped scenes with several people


@pytest.mark.parametrize("name, people", [
    ("duo-search-room", ["alex", "blake"]),
    ("trio-crossing", ["pat", "quinn", "rory"]),
    ("demo-crowd", ["dana", "eli", "fay", "gus"]),
])
def test_people_scenes_render_everyone(name, people):
    f = Simulator(load_scene(name), width=160, height=120).frame(0)
    assert [p.name for p in f.truth.people] == people
    assert all(p.head_visible for p in f.truth.people)
    assert set(np.unique(owner_person(f.truth.pixel_owner))) == {-1, *range(len(people))}


def test_duo_search_room_looks_as_its_header_says():
    sim = Simulator(load_scene("duo-search-room"), width=160, height=120)
    looks = {p.name: [(round(s.t0, 2), min(round(s.t1, 2), 30.0), s.label) for s in tr.segments if s.label]
             for p, tr in zip(sim.scene.people(), sim.trajectories)}
    assert looks == {
        "alex": [(1.0, 5.0, "bottle_a"), (7.33, 11.33, "bottle_shared"), (12.33, 15.33, "bottle_a"),
                 (16.33, 21.33, "bottle_shared"), (22.33, 30.0, "bottle_a")],
        "blake": [(1.0, 7.0, "bottle_b"), (9.33, 15.33, "bottle_b"), (16.33, 22.33, "bottle_shared"),
                  (23.33, 30.0, "bottle_b")],
    }
    f = _at(sim, 18.0)  # joint attention: both gaze rays on the shared bottle; every bottle in the camera's view
    assert [p.gaze_object for p in f.truth.people] == ["bottle_shared", "bottle_shared"]
    assert all(o.visible_from_camera for o in f.truth.objects)


def test_trio_crossing_rory_leaves_the_view_comes_back_and_hides_behind_pat():
    sim = Simulator(load_scene("trio-crossing"), width=160, height=120)
    rory = [_at(sim, t).truth.people[2].head_visible for t in (2.0, 8.0, 12.0, 16.5, 19.0, 24.0, 25.7, 28.0)]
    assert rory == [True, False, False, False, True, True, False, True]


# --- speed: the cost of each person (a figure to report, not a check)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_bench_render_people(benchmark, n):
    """demo-crowd at 640x480 (sensor model and truth included) with its first n visitors: the render cost of each
    extra person near the camera. pytest tests/sim/test_people.py -k bench --benchmark-only -s"""
    from hpt4m.config import SCENES_DIR, read_yaml
    from tests.sim.test_bench_render import bench_frames

    data = read_yaml(SCENES_DIR / "demo-crowd.yaml")
    data["subjects"] = data["subjects"][:n]
    f, ms = bench_frames(benchmark, Simulator(parse_scene(data)), rounds=8, warmup=1, every=7)
    assert len(f.truth.people) == n and f.color.shape == (480, 640, 3)
    print(f"\ndemo-crowd 640x480, {n} people: median {ms:.1f} ms per frame")
