"""The workbench's operator-facing behaviour in a real headless Chromium: the subject-left alert stays until it is
acknowledged, seeks replay the map, the classifier switch and the slice slider take effect at once, number boxes
apply when typing stops (Enter), a read-only viewer's controls are greyed out and cannot change the trial, and the printed token hands control to
a viewer."""

from __future__ import annotations

import pytest

from hpt4m_app.panels.engine import slider_label

from .conftest import dismiss_notifications, open_page, slider, wait_for

pytestmark = pytest.mark.browser

ALERT_TITLE = "Subject left: objects undiscovered"


@pytest.fixture(scope="module")
def page(browser, workbench):
    p = open_page(browser, workbench)
    p.set_default_timeout(180_000)  # a loaded machine (software WebGL, many jobs) can stall the page for a while
    dismiss_notifications(p)
    yield p
    p.close()


@pytest.fixture
def paused(workbench):
    workbench.session.playback.pause()
    yield
    workbench.session.playback.play()


def _input_by_label(page, label: str):
    """The input next to the GUI label `label`: a slider's number box, or a text box. viser's label points at the
    control's uuid: a slider carries it (start there: the label's own row may hold another control's input), its
    text box does not, so get_by_label finds nothing: then go through the label's row."""
    lab = page.locator("label", has_text=label).first
    for_id = lab.get_attribute("for")
    anchor = page.locator(f"xpath=//*[@id='{for_id}']") if for_id and page.locator(f"[id='{for_id}']").count() else lab
    return anchor.first.locator("xpath=ancestor::div[.//input[not(@type='hidden')]][1]"
                                "//input[not(@type='hidden')]").first


def test_number_box_applies_on_enter_not_at_each_keystroke(page, workbench, paused):
    path = "thermal.envelope_diameter"  # min 0.05: the "0" of a half-typed "0.5" would be rejected
    seen: list = []
    workbench.session.live.on_change(lambda p, v: seen.append(v) if p == path else None)
    box = _input_by_label(page, slider_label(path))
    box.select_text()
    box.press_sequentially("0.7", delay=150)
    box.press("Enter")
    wait_for(lambda: workbench.session.live.get(path) == 0.7, 60, "the envelope diameter to become 0.7")
    assert seen == [0.7]  # one change, the typed value: no 0, no 0.0 on the way
    assert page.get_by_text("rejected").count() == 0
    workbench.session.set_param(path, 0.5)


def test_slice_slider_shows_its_level(page, workbench):
    wait_for(lambda: (v := workbench.latest_view()) is not None and v.slice_points is not None
             and len(v.slice_points) > 0, 120, "a warm map with a gradient slice")
    path = "thermal.slice_percent"
    try:
        for level in (10, 100, 40):
            workbench.session.set_param(path, float(level))
            wait_for(lambda: page.get_by_text(f"slider slice {level}%").count() > 0, 20,
                     f"the slice table to show the {level}% level")
            wait_for(lambda: (v := workbench.latest_view()) is not None and v.slice_percent == level, 10,
                     "the view to cut at the slider's level")
        v = workbench.latest_view()
        n_40 = len(v.slice_points)
        workbench.session.set_param(path, 100.0)
        wait_for(lambda: (v := workbench.latest_view()) is not None and v.slice_percent == 100.0, 10, "100%")
        v = workbench.latest_view()
        assert len(v.slice_points) >= n_40 or len(v.map_heat) != len(workbench.latest_view().map_heat)
        assert workbench.scene.slice.visible
    finally:
        workbench.session.set_param(path, 75.0)


def test_classifier_switch_takes_effect_at_once(page, workbench):
    from hpt4m.ooi.onnx_model import OnnxClassifier

    onnx_classes = set(OnnxClassifier.from_config(workbench.session.live.config().ooi).classes)
    dropdown = page.locator("label", has_text="Classifier").first.get_attribute("for")
    try:
        page.locator(f"[id='{dropdown}']").click()
        page.get_by_role("option", name="onnx").click()
        wait_for(lambda: workbench.session.applied.get("ooi.classifier") == "onnx", 10, "the engine to take onnx")
        wait_for(lambda: type(workbench.session.engine.ooi.classifier).__name__ == "OnnxClassifier", 10,
                 "the OOI stage to run the ONNX classifier")
        wait_for(lambda: page.get_by_text("classifier onnx").count() > 0, 20, "the slice table to name onnx")

        def onnx_scores():
            v = workbench.latest_view()
            return v is not None and any(set(s) & onnx_classes for s in v.search_scores.values())
        wait_for(onnx_scores, 180, "a slice search scored by the ONNX classes")
        names = sorted(onnx_classes - {"background"})
        wait_for(lambda: any(page.get_by_text(n).count() > 0 for n in names), 20, "an ONNX class in the slice table")
    finally:
        workbench.session.set_param("ooi.classifier", "classic")


def _greyed(page, label: str) -> bool:
    """Whether the slider labelled `label` is greyed out (disabled) on this page."""
    return slider(page, label).get_attribute("aria-disabled") == "true"


@pytest.mark.slow  # 50 s; the token handover below keeps a viewer page in the default run
def test_read_only_viewer_cannot_change_a_parameter(browser, page, workbench, paused):
    viewer = open_page(browser, workbench, width=800, height=600)
    viewer.set_default_timeout(180_000)
    path = "thermal.heat_rate"
    before = workbench.session.live.get(path)
    try:
        wait_for(lambda: viewer.get_by_text("Read-only viewer").count() > 0, 20, "the viewer's role")
        label = slider_label(path)
        wait_for(lambda: _greyed(viewer, label), 10, "the viewer's controls to be greyed out")
        assert viewer.locator("button:disabled", has_text="Reset map").count() == 1
        assert viewer.get_by_role("button", name="Take control").is_enabled()  # its own Role folder stays usable
        thumb = slider(viewer, label)
        thumb.focus()
        for _ in range(3):
            thumb.press("ArrowRight")
        assert abs(float(thumb.get_attribute("aria-valuenow")) - before) < 1e-9
        assert workbench.session.live.get(path) == before
        # the controller's page is not greyed, and its change goes through, logged with its client
        assert not _greyed(page, label)
        thumb = slider(page, label)
        thumb.focus()
        thumb.press("ArrowRight")
        wait_for(lambda: abs(workbench.session.live.get(path) - (before + 0.01)) < 1e-9, 10, "the controller's change")
        assert any("Heat rate" in e.text and e.text.startswith("client ")
                   for e in workbench.session.events.newest_first(system=True))
    finally:
        workbench.session.set_param("thermal.heat_rate", before)
        viewer.close()
        wait_for(lambda: page.get_by_text("You control this trial").count() > 0, 20, "control to come back")


def test_the_token_hands_control_to_a_viewer(browser, page, workbench, paused):
    from hpt4m_app.state.roles import Roles

    viewer = open_page(browser, workbench, width=800, height=600)
    viewer.set_default_timeout(60_000)
    path = "thermal.heat_rate"
    before = workbench.session.live.get(path)
    try:
        wait_for(lambda: viewer.get_by_text("Read-only viewer").count() > 0, 20, "the viewer's role")
        viewer_id = next(c for c in workbench.server.get_clients() if not workbench.roles.may_control(c))
        label = slider_label(path)
        wait_for(lambda: _greyed(viewer, label), 10, "the viewer's controls to be greyed out")
        assert not _greyed(page, label)
        _input_by_label(viewer, "Control token").fill("not-the-token")
        viewer.get_by_role("button", name="Take control").click()
        wait_for(lambda: viewer.get_by_text("Wrong token.").count() > 0, 20, "the wrong token's feedback")
        assert workbench.roles.controller != viewer_id
        _input_by_label(viewer, "Control token").fill(workbench.roles.token)
        viewer.get_by_role("button", name="Take control").click()
        wait_for(lambda: viewer.get_by_text("You control this trial").count() > 0, 20, "control to pass on")
        wait_for(lambda: page.get_by_text("Read-only viewer").count() > 0, 20, "the first client to become a viewer")
        wait_for(lambda: page.get_by_text("Control handed over").count() > 0, 20, "the demoted controller's notice")
        wait_for(lambda: _input_by_label(viewer, "Control token").input_value() == "", 10,
                 "the token box to be emptied (no token left on the page)")
        assert workbench.roles.controller == viewer_id
        wait_for(lambda: _greyed(page, label) and not _greyed(viewer, label), 10, "the greyed controls to swap")
        system = lambda: [e.text for e in workbench.session.events.newest_first(system=True)]  # noqa: E731
        assert f"{Roles.name(viewer_id)} took control with the token" in system()
        # the new controller's change goes through, logged with its name
        thumb = slider(viewer, slider_label(path))
        thumb.focus()
        thumb.press("ArrowRight")
        wait_for(lambda: abs(workbench.session.live.get(path) - (before + 0.01)) < 1e-9, 20, "the new controller's change")
        wait_for(lambda: any(t.startswith(f"{Roles.name(viewer_id)}: Heat rate") for t in system()), 10,
                 "the change in the events, naming the client")
    finally:
        workbench.session.set_param(path, before)
        viewer.close()
        wait_for(lambda: page.get_by_text("You control this trial").count() > 0, 20, "control to come back")
        wait_for(lambda: not _greyed(page, slider_label(path)), 10, "the controls to come back")


def test_seek_replays_the_map_up_to_the_frame(page, workbench, paused):
    target = 260  # after the first discovery of search-room (about frame 180 at this size)
    workbench.session.seek(0)
    wait_for(lambda: workbench.session.latest.frame.index == 0, 60, "the seek to frame 0")
    workbench.session.seek(target)
    wait_for(lambda: page.get_by_text("Seeking").count() > 0, 20, "the replay's progress notice")
    wait_for(lambda: workbench.session.latest.frame.index == target, 300, f"the replay to reach frame {target}")
    v = workbench.latest_view()
    assert v.ooi_type and v.n_discovered >= 1, "the replay did not rebuild the OOI state"
    assert len(v.map_heat) > 0, "the replay did not rebuild the map"
    wait_for(lambda: page.get_by_text("Seeking").count() == 0, 20, "the progress notice to go")
    assert any(e.text.startswith("discovered") for e in workbench.session.events.newest_first())


@pytest.mark.slow  # 50 s: two pages, a seek and an 8 s wait
def test_alert_modal_stays_through_a_seek_until_acknowledged(browser, page, workbench, request):
    from hpt4m_app.state.events import event_line
    from hpt4m.ooi.events import Alert, InstanceInfo

    # the engine's alert (tests/ooi test when it is raised) goes the same way: event_line, then raise_alert
    t, _, text = event_line(Alert(21.0, 630, lost_s=3.0, cls="green_bottle",
                                  undiscovered=(InstanceInfo(3, "green_bottle", [0.0, 1.0, 0.5], "0/2"),)))
    workbench.test_operator.enabled = False  # this test is the operator
    request.addfinalizer(lambda: setattr(workbench.test_operator, "enabled", True))
    workbench.session.raise_alert(text, (("green_bottle #3", (0.0, 1.0, 0.5)),))
    note = page.get_by_text(ALERT_TITLE)
    wait_for(lambda: note.count() > 0, 20, "the alert modal")
    assert page.locator("#alert-banner").get_by_text("green_bottle #3").count() > 0
    wait_for(lambda: workbench.scene.alert_boxes[0].visible, 10, "the pulsing box in 3D")
    later = open_page(browser, workbench, width=800, height=600)  # a client that connects afterwards sees it too
    try:
        wait_for(lambda: later.get_by_text(ALERT_TITLE).count() > 0, 20, "the alert on a later client")
    finally:
        later.close()
    workbench.session.seek(3)  # a new run (as a loop is): the alert is not over until acknowledged
    page.wait_for_timeout(8000)  # discovery notices close after 4 s; the alert must still be there
    assert note.count() > 0 and workbench.session.alert is not None and workbench.scene.alert_boxes[0].visible
    page.get_by_role("button", name="Acknowledge").click()
    wait_for(lambda: page.get_by_text(ALERT_TITLE).count() == 0, 10, "the alert to close when acknowledged")
    assert workbench.session.alert is None
    wait_for(lambda: not workbench.scene.alert_boxes[0].visible, 10, "the pulsing box to go")
    assert any(e.text.endswith("acknowledged the alert") for e in workbench.session.events.newest_first(system=True))
