"""The subject-left alert with several people (issue 24): the team is present while anyone is; it leaves when
the last one does. With the simulator's poses, a person's head out of view is a person gone."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np

from hpt4m.config import Config, PersonEntry
from hpt4m.ooi.stage import OOIStage
from hpt4m.types import HeadPose, PersonTrack, TrackResult


def _pose():
    return HeadPose(np.eye(4), 0.9, 10, 0.0)


def _stage(pose_mode: str) -> OOIStage:
    cfg = Config()
    cfg.thermal.pose = pose_mode
    cfg.ooi.candidate_process = False
    return OOIStage(cfg)


def test_tracked_people_present_while_anyone_is_tracked():
    stage = _stage("tracked")
    try:
        frame = NS(truth=None)
        gone = PersonTrack(0, None, "held", reason="out of view")
        one = TrackResult(pose=None, people=[gone, PersonTrack(1, _pose())])
        nobody = TrackResult(pose=None, people=[gone, PersonTrack(1, None, "held")])
        assert stage._someone_present(frame, NS(pose=None, track=one))  # the primary gone, person 1 still here
        assert not stage._someone_present(frame, NS(pose=None, track=nobody))
        solo = TrackResult(pose=_pose())  # one person: as before, the pose decides
        assert stage._someone_present(frame, NS(pose=solo.pose, track=solo))
        assert not stage._someone_present(frame, NS(pose=None, track=TrackResult(pose=None)))
    finally:
        stage.close()


def test_truth_people_present_while_any_head_is_in_view():
    stage = _stage("truth")
    try:
        people = [PersonTrack(0, _pose(), "truth"), PersonTrack(1, _pose(), "truth")]
        track = TrackResult(pose=people[0].pose, people=people)
        result = NS(pose=people[0].pose, track=track)

        def frame(*visible):
            return NS(truth=NS(helmet_visible=visible[0], people=[NS(index=k, head_visible=v) for k, v in enumerate(visible)]))

        assert stage._someone_present(frame(False, True), result)  # truth poses exist for both: visibility decides
        assert not stage._someone_present(frame(False, False), result)
    finally:
        stage.close()


def test_each_searcher_s_layer_is_slice_searched_and_a_bystander_s_is_not():
    """duo-search-room with the simulator's poses, 1.0-2.7 s: alex dwells on bottle_a, blake on bottle_b. Every
    slice search request searches both layers (a result per person, tagged), each one's attended cluster on their own
    bottle; both runs become dwells. Marked a bystander, blake's layer is not searched."""
    from hpt4m.config import load_config
    from hpt4m.engine import Engine
    from tests.helpers import synthetic_frames

    frames = synthetic_frames("duo-search-room", start=30, n=50, width=320, height=240)
    bottles = {o.name: o for o in frames[0].truth.objects}
    T_wc = frames[0].truth.T_world_camera

    def run(roster):
        cfg = load_config(overrides={"thermal": {"pose": "truth"}, "people": {"roster": roster},
                                     "ooi": {"search_mode": "sync", "candidate_process": False}})
        with Engine(cfg) as engine:
            engine.ooi.search_log = []
            for f in frames:
                engine.step(f)
            return engine.ooi.search_log, engine.ooi.map

    log, m = run([])
    by = {p: [r for r in log if r.person == p] for p in (0, 1)}
    assert len(by[0]) == len(by[1]) >= 10 and {r.person for r in log} == {0, 1}
    for person, bottle in ((0, "bottle_a"), (1, "bottle_b")):
        pos = T_wc[:3, :3] @ bottles[bottle].position_camera + T_wc[:3, 3]
        near = [r for r in by[person] if r.where is not None and np.linalg.norm(r.where - pos) < 0.2]
        assert len(near) >= 0.8 * len(by[person]), (person, [r.where for r in by[person]])
    assert m.ooi_type == "green_bottle" and m.evidence["green_bottle"].dwells >= 2
    log, _ = run([{"id": 1, "role": "bystander"}])
    assert log and {r.person for r in log} == {0}


def test_a_bystander_in_view_does_not_hold_the_alert():
    """The alert waits for the last participant: a bystander still tracked (or, with truth, still in view) is no
    one present."""
    stage = _stage("tracked")
    try:
        stage.config.people.roster = [PersonEntry(1, role="bystander")]
        frame = NS(truth=None)
        track = TrackResult(pose=None, people=[PersonTrack(0, None, "held"), PersonTrack(1, _pose())])
        assert not stage._someone_present(frame, NS(pose=None, track=track))
        stage.config.people.roster = []
        assert stage._someone_present(frame, NS(pose=None, track=track))
    finally:
        stage.close()
    stage = _stage("truth")
    try:
        stage.config.people.roster = [PersonEntry(1, role="bystander")]
        people = [PersonTrack(0, _pose(), "truth"), PersonTrack(1, _pose(), "truth")]
        result = NS(pose=people[0].pose, track=TrackResult(pose=people[0].pose, people=people))
        seen = NS(truth=NS(helmet_visible=False, people=[NS(index=0, head_visible=False),
                                                         NS(index=1, head_visible=True)]))
        assert not stage._someone_present(seen, result)
    finally:
        stage.close()
