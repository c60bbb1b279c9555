"""Several people in the face tracker (hpt4m.tracking.face.people): one person exactly as FaceTracker, the nearest
kept under max_people, posters refused, and identity through a crossing and a re-entry against the simulator's
per-person truth (motmetrics)."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.tracking import make_tracker
from hpt4m.tracking.face.people import PeopleTracker
from hpt4m.tracking.face.tracker import make_face_tracker
from tests.helpers import synthetic_frames


def _cfg(**tracker) -> Config:
    cfg = Config()
    cfg.tracker.kind = "face"
    for k, v in tracker.items():
        setattr(cfg.tracker, k, v)
    return cfg


@pytest.fixture(scope="module")
def sweep():
    return synthetic_frames("face-sweep", n=30)


def test_tracker_face_is_the_people_tracker():
    assert isinstance(make_tracker(_cfg().tracker), PeopleTracker)


def test_one_person_is_face_tracker_exactly(sweep):
    """face-sweep (one person, filter on): the same pose, confidence and reason as FaceTracker on every frame.
    Bit for bit over the first 20 frames; after them the turned face is refined by Open3D's ICP, whose threaded
    sums differ run to run by ~1e-16 (two FaceTrackers differ from each other as much), so from there the
    state and the source must match and the pose within a micrometre / microradian."""
    cfg = _cfg()
    face, people = make_face_tracker(cfg.tracker), make_tracker(cfg.tracker)
    for f in sweep:
        a, b = face.update(f), people.update(f)
        assert (a.pose is None) == (b.pose is None) and a.reason == b.reason, f.index
        assert b.detail.state == a.detail.state
        if a.pose is None:
            assert [p.pose for p in b.people] in ([], [None])
            continue
        if f.index < 20:
            assert np.array_equal(a.pose.T_camera_head, b.pose.T_camera_head), f.index
            assert a.pose.confidence == b.pose.confidence
        else:
            assert np.allclose(a.pose.T_camera_head, b.pose.T_camera_head, rtol=0, atol=1e-6), f.index
        assert [p.id for p in b.people] == [0] and b.people[0].pose is b.pose and b.left_out == 0
        assert b.people[0].source == {"face": "face", "depth-only": "depth"}[a.detail.state]


def test_max_people_one_keeps_the_nearest_and_counts_the_rest():
    """demo-crowd's first frames: dana (1.05 m) and gus (1.9 m) face the camera (eli is turned, fay half out of the
    image, the poster is refused): with max_people 1 only dana is tracked and gus is left out."""
    frames = synthetic_frames("demo-crowd", n=4)
    one, four = make_tracker(_cfg(max_people=1).tracker), make_tracker(_cfg().tracker)
    for f in frames:
        r1, r4 = one.update(f), four.update(f)
    truth = {p.name: p.T_camera_head[:3, 3] for p in frames[-1].truth.people}
    assert [p.id for p in r1.people] == [0] and r1.left_out >= 1
    assert np.linalg.norm(r1.people[0].pose.T_camera_head[:3, 3] - truth["dana"]) < 0.1
    # with room for four: dana and gus, each their own id, and no track on the poster (3.7 m, on the back wall)
    pos = [p.pose.T_camera_head[:3, 3] for p in r4.people if p.pose is not None]
    assert len(pos) == 2 and r4.left_out == 0
    assert sorted(min(np.linalg.norm(q - t) for q in pos) < 0.1 for t in truth.values()) == [False, False, True, True]
    assert all(q[2] < 3.0 for q in pos)  # nothing at the poster's depth


@pytest.mark.slow
def test_identity_through_crossings_and_a_reentry():
    """trio-crossing, all 30 s: quinn passes behind pat three times, rory leaves the view for ~10 s and comes back;
    against the truth with motmetrics: no ID switches, rory's old id back, IDF1 and tracked share high."""
    from hpt4m.evaluation.people import people_metrics, run_people
    from hpt4m.sources import open_source

    with open_source("synthetic:trio-crossing") as src:
        m = people_metrics(run_people(src, make_tracker(_cfg().tracker)))
    assert m["true_people"] == 3 and m["tracked_ids"] <= 4
    assert m["num_switches"] == 0, m
    assert all(e["old_id_back"] for e in m["people"]["rory"]["reentries"]) and m["people"]["rory"]["reentries"], m
    assert m["idf1"] >= 0.95, m
    # pat and quinn are tracked on nearly every head-visible frame; rory is not (about 0.76): walking back in
    # side-on, and passing behind the others with the face away, he has no frontal face for FaceTracker's cold
    # start (tracker.face.cold_start_yaw_deg) for about 2 s each time (docs/people.md, "Shortfalls")
    assert m["people"]["pat"]["tracked_share"] >= 0.95 and m["people"]["quinn"]["tracked_share"] >= 0.95, m
    assert m["people"]["rory"]["tracked_share"] >= 0.7, m


def test_appearance_tells_the_two_searchers_apart():
    """duo-search-room: each searcher's face, hair and clothes histograms one second apart are nearer each other
    than the re-identification threshold, and the two searchers are farther apart than it."""
    from hpt4m.tracking.face.people import appearance, appearance_distance, face_position

    tracker = make_tracker(_cfg().tracker)
    looks = []
    for f in synthetic_frames("duo-search-room", indices=[0, 30]):
        faces = sorted(tracker.template.detector.detect(f.color), key=lambda b: b.centre[0])  # left to right
        assert len(faces) == 2
        looks.append([appearance(f, b.box, face_position(f, b.box)[2] - 0.09) for b in faces])
    limit = tracker.cfg.people_reid_max_distance
    same = [appearance_distance(looks[0][k], looks[1][k]) for k in (0, 1)]
    other = [appearance_distance(looks[0][0], looks[1][1]), appearance_distance(looks[0][1], looks[1][0])]
    assert max(same) < limit < min(other), (same, other)


# two people side by side whose heads come within 0.24 m (their depth merges: head_radius 0.12 round each head
# touches, the shoulders overlap), from 0.5 m apart, both facing the camera 1.1 m off
_CLOSE_SCENE = """
name: close-pair
description: "Two people side by side step together until their heads are 0.24 m apart."
camera: {position: [0.3, 2.5, 1.55], look_at: [2.5, 2.5, 1.5]}
room: {size: [4.0, 5.0, 2.8]}
sensor: {range: {max_range: 6.0}}
objects:
  - {name: lens, cls: red_ball, position: [0.35, 2.5, 1.45]}
subjects:
  - name: ann
    head: face
    face: {texture: obama, hair_color: [38, 32, 30], scale: [1.02, 1.05, 1.07]}
    head_height: 1.64
    body: {shirt_color: [60, 75, 120], trousers_color: [50, 50, 58], skin_color: [152, 97, 83]}
    trajectory:
      kind: search
      duration: 2.6
      position: [1.4, 2.75]
      yaw_deg: 180.0
      walk_speed: 0.5
      transition: 0.3
      waypoints:
        - {position: [1.4, 2.75], look_at: lens, dwell: 0.6}
        - {position: [1.4, 2.62], look_at: lens, dwell: 1.2}
  - name: ben
    head: face
    face: {texture: biden, hair_color: [185, 182, 175], scale: [1.0, 0.97, 1.0]}
    head_height: 1.66
    body: {shirt_color: [140, 60, 45], trousers_color: [80, 70, 55], skin_color: [221, 164, 138]}
    trajectory:
      kind: search
      duration: 2.6
      position: [1.4, 2.25]
      yaw_deg: 180.0
      walk_speed: 0.5
      transition: 0.3
      waypoints:
        - {position: [1.4, 2.25], look_at: lens, dwell: 0.6}
        - {position: [1.4, 2.38], look_at: lens, dwell: 1.2}
ambient: 0.35
lights:
  - {position: [1.0, 2.5, 2.6], intensity: 0.35}
  - {position: [0.8, 1.5, 2.0], intensity: 0.3}
  - {position: [0.8, 3.5, 2.0], intensity: 0.3}
"""


def test_heads_whose_depth_merges_keep_their_ids_at_low_confidence(tmp_path):
    """Two heads side by side 0.24 m apart (under tracker.face.people_merge_distance): every tracked pose stays on
    the same true person (by position) from the first frame to the last, and while the heads are that close each
    pose is flagged ("depth merged with person N") at people_merged_confidence, under thermal.confidence_full, so
    the map heats less from it; while they are 0.5 m apart nothing is flagged."""
    from hpt4m.sources import open_source

    path = tmp_path / "close-pair.yaml"
    path.write_text(_CLOSE_SCENE)
    cfg = _cfg()
    face = cfg.tracker.section("face")
    assert face.people_merged_confidence < cfg.thermal.confidence_full
    tracker = make_tracker(cfg.tracker)
    name_of: dict[int, str] = {}
    apart = close = both = 0
    with open_source(str(path), width=320, height=240) as src:
        frames = list(src)
    for f in frames:
        r = tracker.update(f)
        truth = {p.name: p.T_camera_head[:3, 3] for p in f.truth.people}
        gap = float(np.linalg.norm(truth["ann"] - truth["ben"]))
        tracked = [p for p in r.people if p.pose is not None]
        for p in tracked:
            pos = p.pose.T_camera_head[:3, 3]
            who = min(truth, key=lambda k: np.linalg.norm(truth[k] - pos))
            assert np.linalg.norm(truth[who] - pos) < 0.06, (f.index, p.id, who)
            assert name_of.setdefault(p.id, who) == who, f"frame {f.index}: id {p.id} swapped to {who}"
        if gap > 0.45:
            apart += 1
            assert len(tracked) == 2 or f.index < 2, f.index
            assert all("depth merged" not in p.detail.note for p in tracked), f.index
        elif gap < 0.245:
            close += 1
            both += len(tracked) == 2
            assert len(r.people) == 2, f.index  # one of them may be held a frame (depth-only ICP on merged depth)
            for p in tracked:
                other = next(q for q in r.people if q.id != p.id)
                assert p.pose.confidence <= face.people_merged_confidence, (f.index, p.id, p.pose.confidence)
                assert f"depth merged with person {other.id}" in p.detail.note, (f.index, p.detail.note)
    assert sorted(name_of.values()) == ["ann", "ben"] and len(name_of) == 2
    assert apart >= 15 and close >= 30 and both >= 0.8 * close, (apart, close, both)


def test_no_one_left_out_while_slots_are_free():
    """demo-crowd (four visitors, max_people 4, a poster): nobody is ever left out. Before, a new track that failed to
    start (eli's face turned past the landmark range) held the fourth slot through the next detection, and the
    poster, tried again every 3 s, was counted as left out at 3.0 s with two people tracked."""
    tracker = make_tracker(_cfg().tracker)
    assert tracker.max_people == 4
    for f in synthetic_frames("demo-crowd", n=92):
        r = tracker.update(f)
        assert r.left_out == 0, (f.index, [(p.id, p.source, p.reason) for p in r.people])


def test_shoulders_registered_less_often_with_others_in_view():
    """tracker.face.people_body_every: alone, the shoulders follow at every head-model update (FaceTracker's own
    steps); with others in view, at every people_body_every-th update only (model_every 3, people_body_every 3:
    face-tracked frames 1, 10, 19, ...). Off (1) by default."""
    cfg = _cfg()
    face = cfg.tracker.section("face")
    assert (face.model_every, face.people_body_every) == (3, 1)  # off by default: every update, as one person
    face.people_body_every = 3
    trk = make_tracker(cfg.tracker).template

    def follows(alone: bool) -> list[int]:
        trk.alone, out = alone, []
        for n in range(1, 29):
            trk._face_frames = n
            if (n - 1) % face.model_every == 0 and trk._follow_body_now():
                out.append(n)
        return out

    assert follows(True) == [1, 4, 7, 10, 13, 16, 19, 22, 25, 28]
    assert follows(False) == [1, 10, 19, 28]


def test_model_clouds_lag_only_with_others_in_view():
    """tracker.face.people_model_refresh: with two people in view (duo-search-room), while their faces are tracked,
    each one's shoulder and head-and-shoulder models rebuild their ICP clouds only once that share of new points
    joined; the head's own model (turned faces, depth-only poses) at every join, and every model on a depth-only
    frame; one person alone (face-sweep) at every join, FaceTracker's own."""
    cfg = _cfg()
    face = cfg.tracker.section("face")
    assert face.people_model_refresh == 0.0  # off by default: every join, as one person
    face.people_model_refresh = share = 0.05
    tracker = make_tracker(cfg.tracker)
    frames = synthetic_frames("duo-search-room", n=4)
    for f in frames[:3]:
        r = tracker.update(f)
    assert [p.source for p in r.people] == ["face", "face"]
    assert len(tracker.active) == 2
    for p in tracker.active:
        trk = p.tracker
        assert trk.body.model.refresh_share == share and trk.walk_model.refresh_share == share
        assert trk.model.refresh_share == 0.0
    p = tracker.active[0]
    p.tracker.depth_only_since = frames[2].timestamp  # as if depth alone carried the last pose
    tracker._run(p, frames[3], False, [])
    assert p.tracker.body.model.refresh_share == 0.0 and p.tracker.walk_model.refresh_share == 0.0
    alone = make_tracker(cfg.tracker)
    for f in synthetic_frames("face-sweep", n=2):
        alone.update(f)
    (p,) = alone.active
    assert p.tracker.body.model.refresh_share == 0.0 and p.tracker.walk_model.refresh_share == 0.0


@pytest.mark.parametrize("true_yaw, landmarks_yaw", [(65.0, 35.0), (-70.0, -30.0), (80.0, 30.0)])
def test_a_return_side_on_restarts_from_the_stored_head_model(face_scene, true_yaw, landmarks_yaw):
    """A person back with the face turned past the cold start's range (the landmarks under-estimate the turn:
    35° for 65°): their head model from before (views at -40..40°), registered to the head's depth from turns on
    the landmarks' side, gives the pose (the rendered head, no noise: within 1°), depth-only at low confidence, and
    the tracker goes on from it with the stored model."""
    from tests.tracking.face.facerender import pose

    from hpt4m.geometry import rotation_angle
    from hpt4m.tracking.face.detail import STATE_DEPTH
    from hpt4m.tracking.face.headmodel import HeadModel, head_points

    trk = make_tracker(_cfg().tracker).template
    cfg = trk.cfg
    model = HeadModel(cfg.model_voxel, cfg.model_max_points)
    for yaw in (-40, -20, 0, 20, 40):
        T = pose(yaw, distance=1.5)
        model.add(head_points(face_scene.render(T), T, cfg.head_radius), T)
    T_true = pose(true_yaw, distance=1.5)
    frame = face_scene.render(T_true, index=7)
    guess = T_true[:3, 3] + np.array([0.03, 0.0, -0.04])  # the face's box depth pushed back: a few cm off
    kept = (model, HeadModel(cfg.model_voxel, cfg.model_max_points), None)
    trk.color_pose = (6, pose(landmarks_yaw, distance=1.5))  # the landmarks of another frame: no hint now
    res, why = trk.restart_from_depth(frame, guess, kept, confidence=0.2)
    assert res is None and "no landmarks this frame" in why
    assert trk.model is model  # kept for the next try
    trk.color_pose = (7, pose(landmarks_yaw, distance=1.5))
    res, why = trk.restart_from_depth(frame, guess, kept, confidence=0.2)
    assert res is not None, why
    assert np.degrees(rotation_angle(res.pose.T_camera_head[:3, :3], T_true[:3, :3])) < 1.0
    assert np.linalg.norm(res.pose.T_camera_head[:3, 3] - T_true[:3, 3]) < 0.005
    assert res.pose.confidence <= 0.2 and res.detail.state == STATE_DEPTH and "restart" in res.detail.note
    assert trk.last_T is not None and trk.depth_only_since == frame.timestamp and trk.model is model


def test_a_restarted_pose_waits_for_a_frontal_face_to_confirm_it(face_scene):
    """After a depth-only restart (unconfirmed), a face turned past cold_start_yaw_deg is not taken even with a head
    model (the landmarks under-estimate such turns): depth goes on; one person's FaceTracker takes the same face."""
    from tests.tracking.face.facerender import pose

    from hpt4m.tracking.face.detail import STATE_DEPTH, STATE_FACE

    def run(unconfirmed: bool):
        trk = make_tracker(_cfg().tracker).template
        for i, yaw in enumerate((0, 5, 10, 15, 20, 25, 30, 35)):  # frontal views: the head model grows
            r = trk.update(face_scene.render(pose(yaw, distance=1.0), t=i / 30, index=i))
        assert r.detail.state == STATE_FACE and len(trk.model)
        trk.unconfirmed = unconfirmed
        return trk.update(face_scene.render(pose(48.0, distance=1.0), t=8 / 30, index=8))

    seen, waiting = run(False), run(True)
    assert seen.pose is not None and seen.detail.state == STATE_FACE
    assert waiting.pose is not None and waiting.detail.state == STATE_DEPTH
    assert "waiting for a frontal view" in waiting.detail.note
