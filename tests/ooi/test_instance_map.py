"""OOI map: type from confident dwells (and changing with the evidence), instance states, alert, table."""

from __future__ import annotations

import csv
import io

import numpy as np

from hpt4m.ooi.candidates import Candidate
from hpt4m.ooi.events import Alert, Discovery, InstanceInfo, TypeFound, events_jsonl
from hpt4m.ooi.instance_map import CURRENT, DISCOVERED, UNDISCOVERED, MapParams, OOIMap
from hpt4m.ooi.slice_search import SliceSearchResult

FPS = 30.0


def search(i: int, cls, score: float) -> SliceSearchResult:
    return SliceSearchResult(i, i / FPS, [], best_level=60.0 if cls else None, best_class=cls, best_score=score)


def feed(m: OOIMap, start: int, n: int, cls, score: float) -> int:
    for i in range(start, start + n):
        m.add_search(search(i, cls, score))
    return start + n


def cand(pos, cls="green_bottle", score=0.9) -> Candidate:
    scores = {"green_bottle": 0.0, "red_ball": 0.0, "background": 1.0 - score}
    scores[cls] = score
    return Candidate(np.asarray(pos, dtype=float), np.array([0.1, 0.1, 0.3]), (0, 0, 10, 10), np.ones((10, 10), bool), 50, scores)


def test_type_needs_a_confident_dwell_and_follows_the_evidence():
    m = OOIMap(MapParams(dwell_time=1.0, confident_score=0.5))
    i = feed(m, 0, 20, "green_bottle", 0.9)  # 0.63 s: not a dwell yet
    assert m.ooi_type is None
    i = feed(m, i, 11, "green_bottle", 0.9)  # t = 1.0 s after the first
    assert m.ooi_type == "green_bottle" and m.evidence["green_bottle"].dwells == 1
    i = feed(m, i, 60, "red_ball", 0.3)  # unconfident: no evidence
    assert "red_ball" not in m.evidence
    i = feed(m, i, 300, "red_ball", 0.95)  # ten seconds on red balls outweigh one second of bottle
    assert m.ooi_type == "red_ball" and m.evidence["red_ball"].score > m.evidence["green_bottle"].score
    assert [(type(e), e.cls) for e in m.events] == [(TypeFound, "green_bottle"), (TypeFound, "red_ball")]
    assert m.events[1].previous == "green_bottle" and "green_bottle" in m.events[1].evidence


def test_a_short_gap_keeps_the_dwell_and_a_long_one_ends_it():
    m = OOIMap(MapParams(dwell_time=1.0, dwell_gap=0.5))
    i = feed(m, 0, 20, "green_bottle", 0.9)
    i = feed(m, i, 6, None, 0.0)  # 0.2 s without a class
    feed(m, i, 12, "green_bottle", 0.9)
    assert m.ooi_type == "green_bottle"
    m = OOIMap(MapParams(dwell_time=1.0, dwell_gap=0.5))
    feed(m, 0, 20, "green_bottle", 0.9)
    feed(m, 60, 20, "green_bottle", 0.9)  # two 0.63 s runs 1.3 s apart
    assert m.ooi_type is None


def test_instances_merge_by_position_and_change_state():
    m = OOIMap(MapParams(dwell_time=1.0, instance_radius=0.3, current_radius=0.15))
    m.add_candidates([cand([1, 0, 0]), cand([3, 0, 0]), cand([5, 0, 0], score=0.2), cand([6, 0, 0], "red_ball")], t=0.0)
    m.add_candidates([cand([1.1, 0, 0]), cand([3, 0.05, 0])], t=3.0)
    assert len(m.instances_all) == 3  # the weak one made none; the red ball is its own
    assert m.instances == []  # no type yet
    feed(m, 0, 40, "green_bottle", 0.9)
    a, b = m.instances
    assert np.allclose(a.position_world, [1.05, 0, 0]) and a.n_seen == 2 and a.first_seen == 0.0
    hot = np.array([[1.0, 0.05, 0.1], [9, 9, 9]])
    for k in range(45):  # 1.5 s with the hot slice on instance a
        m.update_attention(hot, 10 + k / FPS, 1 / FPS, k)
    assert a.state == CURRENT and b.state == UNDISCOVERED
    assert a.discovered_at is not None and abs(a.discovered_at - (10 + 30 / FPS)) < 1e-6
    assert abs(a.dwell_total - 44 / FPS) < 1e-6
    m.update_attention(None, 12.0, 0.5)
    assert a.state == DISCOVERED and m.n_discovered == 1
    ev = [e for e in m.events if isinstance(e, Discovery)]
    assert len(ev) == 1 and ev[0].instance.id == a.id and ev[0].instance.discovered == "1/2"


def test_neighbours_of_other_classes_stay_apart():
    m = OOIMap(MapParams(instance_radius=0.3, instance_overlap=0.1))
    m.add_candidates([cand([0, 0, 0], "red_ball"), cand([0.2, 0, 0], "green_bottle")], t=0.0)
    assert [i.cls for i in m.instances_all] == ["red_ball", "green_bottle"]  # 20 cm apart, two classes: two objects
    m.add_candidates([cand([0.02, 0, 0], "red_ball"), cand([0.25, 0, 0], "green_bottle")], t=1.0)
    m.add_candidates([cand([0.05, 0, 0], "green_bottle")], t=2.0)  # the ball's spot, read as a bottle once
    assert len(m.instances_all) == 2 and [i.n_seen for i in m.instances_all] == [3, 2]
    assert m.instances_all[0].cls == "red_ball"  # two ball votes outweigh the one bottle vote


def test_current_is_the_instance_holding_the_hot_slice_not_its_neighbour():
    m = OOIMap(MapParams(dwell_time=1.0, current_radius=0.15, current_share=0.25))
    m.add_candidates([cand([0, 0, 0], "red_ball"), cand([0.2, 0, 0])], t=0.0)
    ball, bottle = m.instances_all
    # a hot slice on the ball whose rim reaches within 10 cm of the bottle: it brushes the bottle, does not hold it
    hot = np.array([[x, 0.0, 0.0] for x in np.linspace(-0.06, 0.12, 19)])
    heat = np.where(hot[:, 0] < 0.09, 1.0, 0.5)
    shares = m.attention_shares(hot, heat)
    assert shares[0] > 0.8 and 0 < shares[1] < 0.1
    for k in range(40):
        m.update_attention(hot, k / FPS, 1 / FPS, k, hot_heat=heat)
    assert ball.state == CURRENT and bottle.state == UNDISCOVERED and bottle.last_current is None
    assert ball.discovered_at is not None
    m.update_attention(np.zeros((0, 3)), 2.0, 0.5, hot_heat=np.zeros(0))
    assert ball.state == DISCOVERED and m.attention_shares(None).tolist() == [0.0, 0.0]


def test_table_and_csv():
    m = OOIMap()
    m.add_candidates([cand([1, 2, 0.5])], t=0.5)
    feed(m, 0, 40, "green_bottle", 0.9)
    rows = m.table()
    assert rows[0]["cls"] == "green_bottle" and rows[0]["state"] == UNDISCOVERED and rows[0]["discovered_s"] is None
    parsed = list(csv.DictReader(io.StringIO(m.to_csv())))
    assert parsed[0]["x"] == "1.0" and parsed[0]["y"] == "2.0" and parsed[0]["discovered_s"] == ""
    assert list(parsed[0]) == ["id", "number", "cls", "x", "y", "z", "state", "first_seen_s", "discovered_s", "dwell_s",
                               "score", "discovered_by"]
    assert parsed[0]["discovered_by"] == ""  # one person: nobody in particular


def test_alert_when_the_subject_leaves_with_instances_undiscovered():
    m = OOIMap(MapParams(lost_alert_after=3.0))
    m.add_candidates([cand([1, 0, 0])], t=0.0)
    m.update_subject(False, 0.0)
    m.update_subject(False, 5.0)
    assert m.events == []  # no type yet: nothing to alert about
    feed(m, 0, 40, "green_bottle", 0.9)
    m.update_subject(True, 6.0)
    for k in range(200):  # 6.6 s out of view
        m.update_subject(False, 7.0 + k / FPS)
    alerts = [e for e in m.events if isinstance(e, Alert)]
    assert len(alerts) == 1 and alerts[0].to_dict()["alert"] is True and alerts[0].undiscovered[0].id == 0
    assert alerts[0].lost_s >= 3.0 and m.alert and m.lost_for > 6.0
    m.update_subject(True, 20.0)
    assert not m.alert and m.lost_for == 0.0


def test_no_alert_when_all_are_discovered():
    m = OOIMap(MapParams(lost_alert_after=1.0, dwell_time=0.5))
    m.add_candidates([cand([1, 0, 0])], t=0.0)
    feed(m, 0, 40, "green_bottle", 0.9)
    for k in range(30):
        m.update_attention(np.array([[1.0, 0, 0]]), k / FPS, 1 / FPS)
    for k in range(100):
        m.update_subject(False, 2 + k / FPS)
    assert not any(isinstance(e, Alert) for e in m.events)


def test_events_write_the_jsonl_lines_they_always_had():
    """events.jsonl keeps its keys, their order and their values: one line per event, known beforehand."""
    a = InstanceInfo(2, "green_bottle", [1.0, 2.5, 0.75], "2/3", number=1)
    events = [TypeFound(5.0, 150, cls="green_bottle", previous=None, evidence={"green_bottle": {"dwells": 1}}),
              Discovery(12.34, 370, instance=a),
              Alert(20.0, 600, lost_s=3.0, cls="green_bottle", undiscovered=(a,))]
    assert events_jsonl(events).splitlines() == [
        '{"event": "ooi_type", "t": 5.0, "frame": 150, "cls": "green_bottle", "previous": null, '
        '"evidence": {"green_bottle": {"dwells": 1}}}',
        '{"event": "instance_discovered", "t": 12.34, "frame": 370, "id": 2, "number": 1, "cls": "green_bottle", '
        '"position": [1.0, 2.5, 0.75], "discovered": "2/3"}',
        '{"event": "subject_lost", "t": 20.0, "frame": 600, "alert": true, "lost_s": 3.0, "cls": "green_bottle", '
        '"undiscovered": [{"id": 2, "number": 1, "cls": "green_bottle", "position": [1.0, 2.5, 0.75], "discovered": "2/3"}]}']


def test_instances_are_numbered_one_to_n_per_class_and_a_new_map_starts_again():
    """The operator sees bottle #1, #2, #3 (not #9, #10, #12 beside the cups the candidate passes also found)."""
    m = OOIMap(MapParams())
    m.add_candidates([cand([0, 0, 0], "red_ball"), cand([1, 0, 0]), cand([2, 0, 0], "red_ball"), cand([3, 0, 0])], 0.0)
    m.add_candidates([cand([4, 0, 0]), cand([1.01, 0, 0])], 3.0)  # a new bottle, and the second one again
    numbers = {(i.cls, float(i.position_world[0]).__round__()): (i.id, i.number) for i in m.instances_all}
    assert [numbers[("green_bottle", x)][1] for x in (1, 3, 4)] == [1, 2, 3]
    assert [numbers[("red_ball", x)][1] for x in (0, 2)] == [1, 2]
    assert [numbers[("green_bottle", x)][0] for x in (1, 3, 4)] == [1, 3, 4]  # the data's ids stay map-wide
    m.ooi_type = "green_bottle"
    for k in range(40):  # 1.3 s on bottle #2
        m.update_attention(np.array([[3.0, 0, 0]]), k / FPS, 1 / FPS)
    m.update_attention(None, 1.4, 0.0)
    for k in range(4):
        m.update_subject(False, 2.0 + k * 1.5)
    alert = next(e for e in m.events if isinstance(e, Alert))
    assert [u.label for u in alert.undiscovered] == ["#1", "#3"]  # bottle #2 was discovered
    assert [u.name for u in alert.undiscovered] == ["green_bottle #1", "green_bottle #3"]
    fresh = OOIMap(MapParams())
    fresh.add_candidates([cand([9, 0, 0])], 0.0)
    assert fresh.instances_all[0].label == "#1"


def test_a_number_once_given_stays_when_an_older_instance_changes_class():
    """The search-room defect: bottle #1 turning into a cup renumbered the later bottles (#3 became #2), so the
    alert's "green_bottle #3" and the box's "#2" named one bottle. Numbers are given once per class and kept."""
    m = OOIMap(MapParams())
    m.add_candidates([cand([1, 0, 0]), cand([2, 0, 0]), cand([3, 0, 0])], 0.0)
    a, b, c = m.instances_all
    assert [i.name for i in (a, b, c)] == ["green_bottle #1", "green_bottle #2", "green_bottle #3"]
    for k in range(3):  # three passes see the first one as a cup: its votes move it to that class
        m.add_candidates([cand([1.01, 0, 0], "cup"), cand([1.01, 0, 0], "cup")], 1.0 + k)
    assert a.cls == "cup" and len(m.instances_all) == 3
    assert [i.name for i in (a, b, c)] == ["cup #1", "green_bottle #2", "green_bottle #3"]  # b and c keep theirs
    m.add_candidates([cand([4, 0, 0])], 5.0)  # a new bottle takes the next number, never a freed one
    assert m.instances_all[3].name == "green_bottle #4"
    for k in range(8):  # the votes move the cup back: it is bottle #1 again, no other bottle took that name
        m.add_candidates([cand([1.01, 0, 0]), cand([1.01, 0, 0])], 6.0 + k)
    assert a.name == "green_bottle #1" and a.numbers == {"green_bottle": 1, "cup": 1}
    names = [i.name for i in m.instances_all]
    assert len(set(names)) == len(names)
    assert [r["number"] for r in m.table()] == [i.number for i in m.instances]


def dwell_at(m: OOIMap, start: int, n: int, cls: str, where, score: float = 0.8, step: int = 1) -> int:
    """n confident searches of `cls`, one every `step` frames, whose winning level's attended cluster is centred at
    `where` (world, m); returns the frame after the last."""
    from hpt4m.ooi.slice_search import LevelResult
    from hpt4m.types import ROI

    roi = ROI((0, 0, 10, 10), np.ones((10, 10), bool), np.asarray(where, dtype=float), 1.0, 20, 40.0)
    for i in range(start, start + n * step, step):
        lv = LevelResult(40.0, roi, {cls: score, "background": 1.0 - score})
        m.add_search(SliceSearchResult(i, i / FPS, [lv], best_level=40.0, best_class=cls, best_score=score))
    return start + n * step


def test_a_confident_dwell_where_the_view_has_no_instance_makes_one():
    # a flat screwdriver 25 cm behind a drill: the candidate pass found only the drill
    m = OOIMap(MapParams(dwell_time=1.0, instance_radius=0.3, instance_overlap=0.1))
    m.add_candidates([cand([1.5, 2.3, 0.9], "drill")], 0.0)
    i = dwell_at(m, 0, 40, "screwdriver", [1.7, 2.32, 0.75])
    assert [(x.cls, x.origin) for x in m.instances_all] == [("drill", "view"), ("screwdriver", "dwell")]
    made = m.instances_all[1]
    assert np.allclose(made.position_world, [1.7, 2.32, 0.75]) and made.first_seen == 30 / FPS  # when it became a dwell
    # a dwell on what the view already has (its class within instance_radius) makes nothing new
    i = dwell_at(m, i + 30, 40, "drill", [1.45, 2.35, 0.85])
    # nor one of another class on the spot of an instance (within instance_overlap): the view's class stands
    i = dwell_at(m, i + 30, 40, "paddle", [1.52, 2.3, 0.88])
    # a later dwell on the made instance is that instance, and a later pass merges into it
    dwell_at(m, i + 30, 40, "screwdriver", [1.72, 2.31, 0.75])
    m.add_candidates([cand([1.5, 2.3, 0.9], "drill"), cand([1.7, 2.30, 0.76], "screwdriver")], 5.0)
    assert [(x.cls, x.n_seen) for x in m.instances_all] == [("drill", 2), ("screwdriver", 2)]


def test_a_glance_from_one_object_to_the_next_is_no_dwell_and_makes_no_instance_between_them():
    # face-search-room-facing's phantom: in the first second the subject looked at one bottle, then at another
    # 1.6 m away; the two half-second looks made one confident run of the class, and its dwell instance sat at the
    # median of their centres, in the empty space between the bottles
    a, b = [3.02, 3.07, 1.58], [3.30, 1.61, 1.00]
    m = OOIMap(MapParams(dwell_time=1.0, instance_radius=0.3, instance_overlap=0.1))
    m.add_candidates([cand(a), cand(b)], 0.0)
    i = dwell_at(m, 0, 8, "green_bottle", a, step=2)
    i = dwell_at(m, i, 8, "green_bottle", b, step=2)  # a search every 2nd frame: the run spans 1 s, each look 0.5 s
    assert [x.origin for x in m.instances_all] == ["view", "view"] and "green_bottle" not in m.evidence
    # a real dwell on the second bottle counts, and is that bottle
    dwell_at(m, i, 12, "green_bottle", b, step=2)
    assert m.evidence["green_bottle"].dwells == 1 and [x.origin for x in m.instances_all] == ["view", "view"]


def test_dwells_before_the_first_pass_wait_for_it_and_can_be_switched_off():
    m = OOIMap(MapParams(dwell_time=1.0))
    dwell_at(m, 0, 40, "drill", [1.48, 2.33, 0.9])  # the pass is still running: nothing yet
    assert m.instances_all == []
    m.add_candidates([cand([1.5, 2.3, 0.9], "drill")], 1.5)  # the pass has the drill: the waiting dwell is it
    assert [(x.cls, x.origin) for x in m.instances_all] == [("drill", "view")]
    off = OOIMap(MapParams(dwell_time=1.0, dwell_instances=False))
    off.add_candidates([], 0.0)
    dwell_at(off, 0, 40, "screwdriver", [1.7, 2.32, 0.75])
    assert off.instances_all == [] and off.ooi_type == "screwdriver"


def test_a_dwell_instance_sits_where_the_run_agrees_not_where_its_first_search_was():
    # the run's first searches still caught the heat on the object looked at before (20 cm off, within
    # instance_radius so the run goes on); the later ones agree on the attended object: the instance is there
    m = OOIMap(MapParams(dwell_time=1.0, instance_radius=0.3, instance_overlap=0.1))
    m.add_candidates([cand([1.5, 2.3, 0.9], "drill")], 0.0)
    true = np.array([2.4, 2.32, 0.75])
    i = dwell_at(m, 0, 2, "screwdriver", true + [0.2, 0.0, 0.0])
    rng = np.random.default_rng(3)
    for k in range(38):
        i = dwell_at(m, i, 1, "screwdriver", true + rng.normal(0.0, 0.005, 3))
    made = [x for x in m.instances_all if x.origin == "dwell"]
    assert len(made) == 1 and made[0].cls == "screwdriver"
    assert np.linalg.norm(made[0].position_world - true) < 0.02


def test_a_discovery_says_who_made_it_with_several_people():
    """Several people: the person whose own run on an instance reached dwell_time discovered it (the instance's
    row and the event; events.jsonl gets "by", one person's events keep their keys, as above). Two people on two
    instances at once discover one each; glances in turns by two people add up to no discovery."""
    from hpt4m_app.state.events import event_line

    m = OOIMap(MapParams(dwell_time=1.0, dwell_gap=0.5))
    m.add_candidates([cand([1, 0, 0]), cand([0, 1, 0]), cand([0, 0, 1])], t=0.0)
    feed(m, 0, 40, "green_bottle", 0.9)
    a, b, c = np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]), np.array([[0, 0, 1.0]])
    none = np.zeros((0, 3))
    for k in range(40):  # 7 on a, 8 on b, both at once for 1.3 s
        m.update_people_attention({7: (a, None), 8: (b, None)}, k / FPS, 1 / FPS)
    for k in range(120):  # then c, by 7 and 8 in turns of 0.6 s each: 4 s on it, nobody's run longer than 0.6 s
        turn = (k // 18) % 2
        m.update_people_attention({7: (c if turn == 0 else none, None), 8: (c if turn else none, None)},
                                  2.0 + k / FPS, 1 / FPS)
    found = {e.instance.id: e.by for e in m.events if isinstance(e, Discovery)}
    assert found == {0: 7, 1: 8} and m.instances[2].discovered_at is None and m.instances[2].dwell_total > 3.5
    assert m.instances[0].row()["discovered_by"] == 7 and set(m.instances[2].attended_by) == {7, 8}
    d = next(e for e in m.events if isinstance(e, Discovery))
    assert d.to_dict()["by"] == 7
    assert event_line(d)[2].endswith("by person 7")


def test_two_searchers_dwelling_on_two_classes_at_once_are_two_dwells():
    """Several people: each searcher's slice searches make their own run (SliceSearchResult.person), so two people
    dwelling at once on a bottle and a ball, their searches interleaved, give a dwell each; as one stream the
    class changes at every search and no run lasts."""
    def interleaved(person_a, person_b):
        m = OOIMap(MapParams(dwell_time=1.0))
        for i in range(40):
            for person, cls in ((person_a, "green_bottle"), (person_b, "red_ball")):
                r = search(i, cls, 0.9)
                r.person = person
                m.add_search(r)
        return m

    m = interleaved(0, 1)
    assert m.evidence["green_bottle"].dwells == 1 and m.evidence["red_ball"].dwells == 1 and m.ooi_type is not None
    assert interleaved(None, None).evidence == {}


def test_the_alert_lists_what_each_participant_never_attended():
    """Two instances; person 3 attends the first (their own hot slice on it), person 5 nothing: the alert, when the
    last one has left, lists the second as undiscovered, and per participant what they never attended."""
    m = OOIMap(MapParams(lost_alert_after=1.0, dwell_time=0.5))
    m.add_candidates([cand([1, 0, 0]), cand([0, 1, 0])], t=0.0)
    feed(m, 0, 40, "green_bottle", 0.9)
    for k in range(30):
        t = k / FPS
        m.update_people_attention({3: (np.array([[1.0, 0, 0]]), None), 5: (np.zeros((0, 3)), None)}, t, 1 / FPS)
    assert list(m.instances[0].attended_by) == [3] and abs(m.instances[0].attended_by[3] - 1.0) < 1e-9
    assert m.instances[1].attended_by == {}
    for k in range(60):
        m.update_subject(False, 2 + k / FPS, participants=[3, 5])
    (alert,) = [e for e in m.events if isinstance(e, Alert)]
    assert [i.id for i in alert.undiscovered] == [1]
    assert [(p.person, [i.id for i in p.instances]) for p in alert.never_attended] == [(3, [1]), (5, [0, 1])]
    d = alert.to_dict()
    assert d["never_attended"][1] == {"person": 5, "instances": [i.to_dict() for i in alert.never_attended[1].instances]}
    m2 = OOIMap(MapParams(lost_alert_after=1.0))  # one person: the alert's keys as they always were
    m2.add_candidates([cand([1, 0, 0])], t=0.0)
    feed(m2, 0, 40, "green_bottle", 0.9)
    for k in range(60):
        m2.update_subject(False, 2 + k / FPS)
    assert "never_attended" not in [e for e in m2.events if isinstance(e, Alert)][0].to_dict()
