"""The workbench's operator-facing behaviour in a real headless Chromium: the subject-left alert stays until it is
acknowledged, seeks replay the map, the classifier switch and the slice slider take effect at once, typed numbers
apply only on submit (Enter or Apply) however slowly the keystrokes come, no tooltip covers the controls, a read-only
viewer sees values as text and cannot change the trial, and the printed token hands control to a viewer."""

from __future__ import annotations

import pytest

from hpt4m_app.panels.engine import SLIDERS, slider_label

import random

from .conftest import apply_form, dismiss_notifications, open_page, read_only_line, slider, tooltips, wait_for

pytestmark = pytest.mark.browser

ALERT_TITLE = "Subject left: objects undiscovered"
SLIDERS_LABEL = {path: label for path, (label, _) in SLIDERS.items()}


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


def _type_slowly(page, box, text: str, rng: random.Random) -> None:
    """Keystrokes 150 ms +- 60 ms apart (the issue's were 150 ms, reaching a loaded server 2-4 s apart)."""
    for ch in text:
        box.press(ch)
        page.wait_for_timeout(150 + rng.uniform(-60, 60))


@pytest.mark.parametrize("path, submit", [("thermal.envelope_diameter", "Enter"), ("thermal.heat_rate", "Apply")])
def test_typed_numbers_apply_only_on_submit(page, workbench, paused, path, submit):
    """'0.5' typed slowly over '1.5': the live parameter takes no value on the way ('0' would be refused for the
    envelope, min 0.05, and once rewrote the box to 1.5, ending at 1.55), the page says it is typed, not applied,
    and Enter in the box (or Apply) applies exactly 0.5, once."""
    session = workbench.session
    original = session.live.get(path)
    session.set_param(path, 1.5)
    box = _input_by_label(page, slider_label(path))
    wait_for(lambda: box.input_value() == "1.5", 30, "the box to show 1.5")
    seen: list = []
    remove = session.live.on_change(lambda p, v: seen.append(v) if p == path else None)
    try:
        box.select_text()
        _type_slowly(page, box, "0.5", random.Random(path))
        page.wait_for_timeout(3000)  # longer than any settle delay: still nothing may apply
        assert seen == [] and session.live.get(path) == 1.5
        assert box.input_value() == "0.5"  # never rewritten while typing
        pending = page.locator("span", has_text="typed, not applied:")
        wait_for(lambda: pending.count() > 0, 30, "the 'typed, not applied' line")
        assert f"{SLIDERS_LABEL[path]} 0.5 (now 1.5)" in pending.first.inner_text()
        box.press("Enter") if submit == "Enter" else apply_form(page)
        wait_for(lambda: session.live.get(path) == 0.5, 60, f"{path} to become 0.5")
        wait_for(lambda: seen, 10, "the change to reach its listeners")  # they hear it after the value is stored
        wait_for(lambda: session.applied.get(path) == 0.5, 30, "the engine to apply it")
        assert seen == [0.5]  # one change, the typed value: no 0, 0.0 or 1.55 on the way
        wait_for(lambda: pending.count() == 0, 30, "the pending line to go")
        assert page.get_by_text("refused").count() == 0
    finally:
        remove()
        session.set_param(path, original)


def test_a_refused_value_stays_in_the_box_with_its_error(page, workbench, paused):
    path = "thermal.envelope_diameter"  # 0.05 .. 3 m
    session = workbench.session
    before = session.live.get(path)
    box = _input_by_label(page, slider_label(path))
    box.select_text()
    box.press_sequentially("0.01", delay=100)
    box.press("Enter")  # submitted while the box still holds it (the browser clamps it only on leaving the box)
    error = page.get_by_text("Envelope diameter: refused:")
    wait_for(lambda: error.count() > 0, 60, "the refusal under its control")
    assert box.input_value() == "0.01" and session.live.get(path) == before
    box.select_text()
    box.press_sequentially("0.6", delay=100)
    box.press("Enter")
    wait_for(lambda: session.live.get(path) == 0.6, 60, "the corrected value to apply")
    wait_for(lambda: error.count() == 0, 30, "the refusal to go")
    session.set_param(path, before)


def test_no_tooltip_covers_the_controls(page, workbench, paused):
    """Hover each control of Role and Engine, then move away: no tooltip opens over its neighbours (the controls'
    help is text in 'About these controls'); the form's own 'unsubmitted changes' tooltip closes on leaving."""
    for label in ("Heat rate", "Cool rate", "Envelope diameter", "Gradient slice", "Map mode", "Occlusion",
                  "Classifier", "Tracker", "Model", "Head-motion weighting"):
        lab = page.locator("label", has_text=label).first
        target = page.locator(f"[id='{lab.get_attribute('for')}']").first
        target.hover()
        page.wait_for_timeout(900)  # viser opens a hint's tooltip after 500 ms
        assert tooltips(page) == 0, f"a tooltip over the controls while hovering {label}"
        page.mouse.move(200, 200)
    for name in ("Reset view", "Refresh models", "Apply"):
        page.get_by_role("button", name=name).first.hover()
        page.wait_for_timeout(900)
        assert tooltips(page) == 0, f"a tooltip while hovering {name}"
    page.get_by_text("About these controls", exact=True).click()
    wait_for(lambda: page.get_by_text("Heat gained per second").count() > 0, 30, "the help text")
    path = "thermal.cool_rate"
    before = workbench.session.live.get(path)
    box = _input_by_label(page, slider_label(path))
    box.select_text()
    box.press_sequentially("0.4", delay=100)
    head = page.get_by_text("Thermal parameters").first
    head.hover()
    wait_for(lambda: tooltips(page) == 1, 30, "the form's 'unsubmitted changes' tooltip")
    page.mouse.move(200, 200)
    wait_for(lambda: tooltips(page) == 0, 30, "the tooltip to close once the pointer has left")
    box.select_text()
    box.press_sequentially(f"{before:g}", delay=100)
    box.press("Enter")
    assert workbench.session.live.get(path) == before


def test_the_panel_covers_no_more_than_the_default_view_leaves_it(page):
    """default_viewpoint frames what matters beside the control panel, taken to cover the page's right PANEL_PX
    pixels (tests/app/test_state.py projects every shipped scene's objects with it): the panel is no wider."""
    from hpt4m_app.state.views import PANEL_PX

    # from the right edge leftwards (past the canvas in the panel's margin), the first point of each row where the
    # 3D canvas shows again: the panel's left edge
    left = page.evaluate("""(ys) => ys.map((y) => {
        let panel = false;
        for (let x = window.innerWidth - 1; x >= 0; x -= 2) {
            const canvas = document.elementFromPoint(x, y)?.tagName === "CANVAS";
            if (!canvas) panel = true;
            else if (panel) return x + 2;
        }
        return 0;
    })""", [120, 300, 500])
    assert min(left) >= page.viewport_size["width"] - PANEL_PX, left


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
    """Whether the slider labelled `label` (its label: 'Heat rate (1/s)') is read-only on this page: the slider
    gone (no label), a line with its value in its place."""
    return (page.locator("label", has_text=label).count() == 0
            and read_only_line(page, label.split(" (")[0]).count() == 1)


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
        assert f"Heat rate: {before:g} 1/s" in read_only_line(viewer, "Heat rate").inner_text()
        assert viewer.locator("input.mantine-NumberInput-input:enabled").count() == 0  # no box looks editable
        assert workbench.session.live.get(path) == before
        # the controller's page is not greyed, and its change goes through, logged with its client
        assert not _greyed(page, label)
        thumb = slider(page, label)
        thumb.focus()
        thumb.press("ArrowRight")
        apply_form(page)
        wait_for(lambda: f"Heat rate: {before + 0.01:g} 1/s" in read_only_line(viewer, "Heat rate").inner_text(), 20,
                 "the viewer's line to follow the change")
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
        assert viewer.locator("input.mantine-NumberInput-input:enabled").count() == 0  # no box looks editable
        assert page.locator("input.mantine-NumberInput-input:enabled").count() >= 4  # the controller's four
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
        apply_form(viewer)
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
