"""Several people on the workbench (issue 24), without a browser: the heat drawn with people hidden, the heat tinted
by person, the events log and the alert naming the people. Known answers throughout."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import PeopleConfig, PersonEntry
from hpt4m.ooi.events import Alert, Discovery, InstanceInfo, PersonMissed
from hpt4m.types import Frame, Intrinsics
from hpt4m_app.state.coloring import (PERSON_TINT_FLOOR, TINT_BACKGROUND, layer_heat, person_color, person_tint,
                                      shown_columns)
from hpt4m_app.state.events import event_line, never_attended_lines

# four voxels, two people (ids 0 and 3): column k is person IDS[k]
LAYERS = np.array([[0.2, 0.6],   # both heated it, person 3 more
                   [0.5, 0.1],   # person 0 more
                   [0.0, 0.4],   # only person 3
                   [0.3, 0.3]],  # a tie
                  np.float32)
IDS = [0, 3]


def test_layer_heat_is_the_highest_shown_layer():
    assert np.allclose(layer_heat(LAYERS, IDS), [0.6, 0.5, 0.4, 0.3])  # none hidden: the team's heat
    assert np.allclose(layer_heat(LAYERS, IDS, {3}), [0.2, 0.5, 0.0, 0.3])  # only person 3 heated voxel 2: cold
    assert np.allclose(layer_heat(LAYERS, IDS, {0}), [0.6, 0.1, 0.4, 0.3])
    assert np.allclose(layer_heat(LAYERS, IDS, {0, 3}), 0.0)  # everyone hidden: nothing drawn
    assert np.allclose(layer_heat(LAYERS, IDS, {7}), [0.6, 0.5, 0.4, 0.3])  # an id with no layer hides nothing
    assert list(shown_columns(IDS, {0})) == [1]
    with pytest.raises(ValueError, match="layer ids"):
        layer_heat(LAYERS, [0])


def test_person_tint_takes_the_hottest_shown_persons_colour_faded_by_heat():
    full = np.array([person_color(0), person_color(3)], np.float64)
    got = person_tint(LAYERS, IDS, np.ones(4)).astype(int)
    # voxel 0: person 3's; voxel 1: person 0's; voxel 2: person 3's; the tie: the first column, person 0
    assert np.array_equal(got, full[[1, 0, 1, 0]].astype(int))
    assert person_color(0) != person_color(3)
    bg = np.array(TINT_BACKGROUND, float)
    dim = person_tint(LAYERS, IDS, np.zeros(4)).astype(int)  # the faintest drawn heat: the floor's share
    assert np.abs(dim - (bg + (full[[1, 0, 1, 0]] - bg) * PERSON_TINT_FLOOR)).max() <= 1
    assert dim[1].tolist() == [255, 236, 180]  # person 0's amber (255, 200, 40) at 35 %: a pale amber
    half = person_tint(LAYERS, IDS, np.full(4, 0.5)).astype(int)
    a = PERSON_TINT_FLOOR + (1 - PERSON_TINT_FLOOR) * 0.5
    assert np.abs(half - (bg + (full[[1, 0, 1, 0]] - bg) * a)).max() <= 1
    # person 3 hidden: every voxel is person 0's (voxel 2 too, which the scene does not draw: its shown heat is 0)
    assert np.array_equal(person_tint(LAYERS, IDS, np.ones(4), {3}).astype(int), np.tile(full[0], (4, 1)).astype(int))
    assert not person_tint(LAYERS, IDS, np.ones(4), {0, 3}).any()  # nobody shown: black
    assert person_tint(LAYERS[:0], IDS, np.ones(0)).shape == (0, 3)


def is_shade(c, ref) -> bool:
    """c is colour ref faded towards the background by some share a in [0, 1] (to rounding)."""
    bg = np.array(TINT_BACKGROUND, float)
    d, r = bg - np.asarray(c, float), bg - np.asarray(ref, float)
    a = float(d @ r / (r @ r))
    return -0.01 <= a <= 1.01 and np.abs(d - a * r).max() <= 1.5


def _view(layers, ids):
    from hpt4m_app.state.views import View

    intr = Intrinsics(40, 30, 40.0, 40.0, 20.0, 15.0)
    frame = Frame(np.zeros((30, 40, 3), np.uint8), np.full((30, 40), 2.0, np.float32), intr, 0.0, 0)
    heat = None if layers is None else layers.max(axis=1)
    return View(frame=frame, T_world_camera=np.eye(4), map_points=np.arange(12, dtype=np.float32).reshape(4, 3),
                map_heat=np.array([0.6, 0.5, 0.4, 0.3], np.float32) if heat is None else heat,
                map_layers=layers, layer_ids=list(ids))


def test_drawn_heat_follows_the_hidden_people_and_leaves_one_person_alone():
    from hpt4m_app.scene import drawn_heat

    v = _view(LAYERS, IDS)
    assert np.allclose(drawn_heat(v), [0.6, 0.5, 0.4, 0.3])
    assert np.allclose(drawn_heat(v, {3}), [0.2, 0.5, 0.0, 0.3])
    one = _view(None, [])  # one person: no layers, nothing to hide
    assert np.array_equal(drawn_heat(one, {0}), one.map_heat)


def test_scene_draws_the_shown_layers_in_the_peoples_colours():
    """A real viser server: SceneView.update_map draws only voxels a shown person heated, in their colours."""
    import viser

    from hpt4m_app.scene import HEAT_MIN, SceneView

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = SceneView(server)
        v = _view(LAYERS, IDS)
        scene.update_map(v)
        assert scene.voxels_shown == 4 and len(scene.voxels.points) == 4
        palette = scene.voxels.colors.copy()
        scene.heat_color = "by person"
        scene.update_map(v)
        hues = {tuple(int(x) for x in c) for c in np.asarray(scene.voxels.colors)}
        assert not np.array_equal(palette, scene.voxels.colors)
        # voxel 0 is person 3's at the top (the hottest drawn: level 1); the others are dimmer shades of theirs
        assert tuple(int(x) for x in scene.voxels.colors[0]) == person_color(3)
        for c, pid in zip(np.asarray(scene.voxels.colors, float), (3, 0, 3, 0)):
            ref = np.array(person_color(pid), float)
            assert is_shade(c, ref), (c, pid)  # the same hue, faded
        assert len(hues) == 4
        scene.hidden_people = {3}
        scene.update_map(v)
        kept = int((layer_heat(LAYERS, IDS, {3}) >= HEAT_MIN).sum())
        assert kept == 3 and scene.voxels_shown == kept and len(scene.voxels.points) == kept
        assert np.array_equal(np.asarray(scene.voxels.points), v.map_points[[0, 1, 3]])
        ref = np.array(person_color(0), float)
        for c in np.asarray(scene.voxels.colors, float):  # all person 0's now, each a faded shade of theirs
            assert is_shade(c, ref), c
        # the slice's dots: where only hidden people heated, none (voxel 2 is person 3's alone)
        v.slice_points, v.slice_layers = v.map_points[[0, 2]], LAYERS[[0, 2]]
        scene.update_map(v)
        assert np.array_equal(np.asarray(scene.slice.points), v.map_points[[0]])
        scene.hidden_people = set()
        scene.update_map(v)
        assert np.array_equal(np.asarray(scene.slice.points), v.map_points[[0, 2]])
        scene.hidden_people = {0, 3}
        scene.update_map(v)
        assert scene.voxels_shown == 0 and not scene.voxels.visible and not scene.slice.visible
    finally:
        server.stop()


ROSTER = PeopleConfig(roster=[PersonEntry(id=0, name="Alex"), PersonEntry(id=1, name="", role="participant")])


def test_discoveries_and_alerts_name_the_people():
    inst = InstanceInfo(2, "green_bottle", [1, 2, 3], "2/3", number=2)
    assert event_line(Discovery(12.34, 370, instance=inst, by=0), ROSTER)[2] == (
        "discovered green_bottle #2 (2/3) by Alex")
    assert event_line(Discovery(12.34, 370, instance=inst, by=1), ROSTER)[2] == (
        "discovered green_bottle #2 (2/3) by person 1")  # unnamed: "person N"
    assert event_line(Discovery(12.34, 370, instance=inst, by=0))[2].endswith(" by person 0")  # no roster
    assert event_line(Discovery(12.34, 370, instance=inst), ROSTER)[2] == "discovered green_bottle #2 (2/3)"  # one
    b3, b4 = (InstanceInfo(i, "green_bottle", [0, 0, 0], "2/4", number=i) for i in (3, 4))
    alert = Alert(28.0, 840, lost_s=2.0, cls="green_bottle", undiscovered=(b3,),
                  never_attended=(PersonMissed(0, (b3, b4)), PersonMissed(1, (b3,))))
    assert never_attended_lines(alert, ROSTER) == ["Alex never attended: green_bottle #3, green_bottle #4",
                                                   "person 1 never attended: green_bottle #3"]
    assert event_line(alert, ROSTER)[1:] == ("alert", "subject lost for 2.0 s; green_bottle #3 undiscovered; "
                                             "Alex never attended: green_bottle #3, green_bottle #4; "
                                             "person 1 never attended: green_bottle #3")
    # someone who attended everything is not listed; one person (no never_attended): the line as before
    assert never_attended_lines(Alert(1.0, 1, undiscovered=(b3,), never_attended=(PersonMissed(0, ()),)), ROSTER) == []
    assert event_line(Alert(1.0, 1, lost_s=2.0, undiscovered=(b3,)), ROSTER)[2] == (
        "subject lost for 2.0 s; green_bottle #3 undiscovered")


def test_alert_modal_lists_what_nobody_found_and_what_each_never_attended():
    from hpt4m_app.notices import alert_html
    from hpt4m_app.session import OpenAlert

    body = alert_html(OpenAlert("subject lost for 2.0 s", (("green_bottle #3", (0.0, 0.0, 0.0)),),
                                ("Alex never attended: green_bottle #3", "B<lake> never attended: green_bottle #1")))
    assert "<li><b>green_bottle #3</b></li>" in body
    assert "<li>Alex never attended: green_bottle #3</li>" in body
    assert "B&lt;lake&gt;" in body  # a name is text, never markup
    one = alert_html(OpenAlert("subject lost for 2.0 s", (("green_bottle #3", (0.0, 0.0, 0.0)),)))
    assert "alert-missed" not in one and "never attended" not in one


def test_the_sessions_alert_names_each_participants_misses_once():
    """Session.engine_alert (the engine's alert event): the log line names them all; the open alert (the modal)
    carries the line without the misses and the misses as its own lines, by the roster's names."""
    from hpt4m_app.session import Session, SessionListener
    from hpt4m_app.settings import load_app_config

    class Heard(SessionListener):
        def __init__(self) -> None:
            self.raised: list[str] = []

        def alert(self, text: str) -> None:
            self.raised.append(text)

    session = Session(load_app_config(overrides={"people": {"roster": [{"id": 0, "name": "Alex"}]}}))
    heard = Heard()
    session.listeners.append(heard)
    b3, b4 = (InstanceInfo(i, "green_bottle", [0, 0, 0], "2/4", number=i) for i in (3, 4))
    alert = Alert(28.0, 840, lost_s=2.0, cls="green_bottle", undiscovered=(b3,),
                  never_attended=(PersonMissed(0, (b3, b4)), PersonMissed(1, (b3,))))

    class NoOOI:  # a frame result without an OOI stage (ooi.stage off): nothing flagged, only what it reads
        ooi = None

    session.engine_alert(alert, NoOOI())
    assert heard.raised == ["subject lost for 2.0 s; green_bottle #3 undiscovered (source time 28.0 s)"]
    assert session.alert.missed == ("Alex never attended: green_bottle #3, green_bottle #4",
                                    "person 1 never attended: green_bottle #3")
    line = session.events.newest_first()[0]
    assert line.kind == "alert" and line.text.endswith("; Alex never attended: green_bottle #3, green_bottle #4; "
                                                       "person 1 never attended: green_bottle #3")
    session.engine_alert(alert, NoOOI(), notify=False)  # replaying: logged, not raised again
    assert len(heard.raised) == 1 and len(session.events.newest_first()) == 2
