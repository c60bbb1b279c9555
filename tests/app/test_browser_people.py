"""The People panel in a real Chromium (issue 24): two people of duo-search-room (the simulator's poses) listed,
one renamed, one marked bystander, then merged; each change in people.roster, in the events log and on the page;
a value the page never offered is refused."""

from __future__ import annotations

import pytest

from tests.app.conftest import CHROMIUM, CHROMIUM_ARGS, dismiss_notifications, open_page, running_workbench, wait_for

pytestmark = pytest.mark.slow


def _labelled(page, label: str):
    """The control whose label reads exactly `label`."""
    import re

    for_id = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first.get_attribute("for")
    return page.locator(f"[id='{for_id}']")


def _row(page, label: str):
    """The GUI row of the control labelled exactly `label` (a text input's id is not its label's `for`)."""
    import re

    return page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first.locator("xpath=ancestor::div[2]")


def _choose(page, label: str, option: str) -> None:
    _labelled(page, label).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_people_panel_rename_bystander_merge(tmp_path):
    from playwright.sync_api import sync_playwright

    with running_workbench(tmp_path, scene="synthetic:duo-search-room", overrides={"ooi": {"stage": False}}) as wb, \
            sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_page(browser, wb, width=1100, height=900)
        page.set_default_timeout(120_000)
        dismiss_notifications(page)
        page.get_by_text("People", exact=True).first.click()  # open the folder
        table = page.locator("#people-table")
        wait_for(lambda: table.count() and "in view" in table.inner_text() and " 1" in table.inner_text(), 60,
                 "both people in the People table")
        roster = lambda: wb.session.live.config().people  # noqa: E731

        _choose(page, "Person", "1")
        name = _row(page, "Name").locator("input")
        name.fill("Blake")
        name.press("Tab")
        _choose(page, "Role", "bystander")
        page.get_by_role("button", name="Apply to person").click()
        wait_for(lambda: roster().name(1) == "Blake" and roster().role(1) == "bystander", 20, "the roster change")
        wait_for(lambda: "Blake" in table.inner_text() and "bystander" in table.inner_text(), 20, "the table to say so")
        texts = [e.text for e in wb.session.events.newest_first()]
        assert any("person 1 named 'Blake' and marked bystander" in t for t in texts), texts[:5]

        _choose(page, "Merge id", "1")
        _choose(page, "into id", "0")
        page.get_by_role("button", name="Merge").click()
        wait_for(lambda: roster().resolve(1) == 0, 20, "the merge")
        wait_for(lambda: "merged into 0" in table.inner_text(), 20, "the table to show the merge")
        # the engine applies it: from now on every frame has one person, under id 0
        wait_for(lambda: wb.latest_view() is not None and wb.latest_view().track is not None
                 and [p.id for p in wb.latest_view().track.people] == [0], 30, "frames with the merged person")
        page.screenshot(path=str(tmp_path / "people.png"))

        # a value the panel never offered (a hand-made browser message) changes nothing
        panel = next(iter(wb.pages.values())).people
        before = list(roster().roster)
        panel.person.value = "99"
        panel._apply(None)  # refused before anything needs the event
        assert list(roster().roster) == before and "choose a person" in panel.feedback.content
        browser.close()


def _heat_now(wb, hidden=()):
    """The latest frame's view and the heat the scene should draw of it with `hidden` people hidden."""
    from hpt4m_app.scene import drawn_heat

    v = wb.latest_view()
    return v, (None if v is None else drawn_heat(v, set(hidden)))


def _shades_of(colors, ref) -> bool:
    """Every colour (K, 3) is `ref` faded towards the page background by some share (person_tint's rule)."""
    import numpy as np

    from hpt4m_app.state.coloring import TINT_BACKGROUND

    bg = np.array(TINT_BACKGROUND, float)
    d, r = bg - np.asarray(colors, float).reshape(-1, 3), bg - np.asarray(ref, float)
    a = d @ r / (r @ r)
    return bool(len(d)) and bool(np.all((a >= -0.01) & (a <= 1.01)) and np.abs(d - a[:, None] * r).max() <= 1.5)


@pytest.mark.timeout(2400)  # two software-WebGL pages on a loaded 2-core machine: minutes per step
def test_heat_by_person_show_hide_and_the_alert_on_controller_and_viewer_pages(tmp_path):
    """duo-search-room (person 0 named Alex in the roster), two pages (the first controls, the second watches):
    "Heat colour: by person" draws each warm voxel in the colour of the person whose layer is hottest there;
    hiding person 1's layer leaves only the voxels person 0 heated; the viewer's page follows both and cannot change
    them. The alert modal on both pages names what each participant never attended, by the roster's names."""
    import numpy as np
    from playwright.sync_api import sync_playwright

    from hpt4m_app.scene import HEAT_MIN
    from hpt4m_app.state.coloring import person_color

    # two pages of software WebGL on a loaded machine: every third pixel, 5 updates a second
    with running_workbench(tmp_path, scene="synthetic:duo-search-room",
                           overrides={"people": {"roster": [{"id": 0, "name": "Alex"}]}, "ooi": {"stage": False}},
                           decimation=3, max_update_hz=5) as wb, sync_playwright() as pw:
        wb.test_operator.enabled = False  # the alert stays open: it is under test here
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = open_page(browser, wb, width=1366, height=900)
        viewer = open_page(browser, wb, width=1100, height=900)
        for p in (page, viewer):
            p.set_default_timeout(240_000)
            dismiss_notifications(p)
        # both people have heated their own voxels (each looks at their own bottle from 1 s)
        wait_for(lambda: (v := wb.latest_view()) is not None and v.layer_ids == [0, 1]
                 and all(((v.map_layers[:, k] >= HEAT_MIN) & (v.map_layers[:, k] > v.map_layers[:, 1 - k])).sum() >= 20
                         for k in (0, 1)), 240, "heat in both people's layers")
        # paused from here until the alert part: each step on these pages takes a while here, and the scene must not
        # reach its end (both walk out at 30 s) meanwhile; the panels and the map still follow a paused session
        wb.session.playback.pause()

        page.get_by_text("Display", exact=True).first.click()
        _choose(page, "Heat colour", "by person")
        wait_for(lambda: wb.session.live.get("server.heat_color") == "by person", 20, "the heat colour choice")
        viewer.get_by_text("Display", exact=True).first.click()
        wait_for(lambda: _labelled(viewer, "Heat colour").input_value() == "by person", 60,
                 "the viewer's page to show the choice")
        assert _labelled(viewer, "Heat colour").is_disabled()  # one scene for all: only the controller chooses
        page.get_by_text("People", exact=True).first.click()
        viewer.get_by_text("People", exact=True).first.click()
        page.wait_for_selector("text=1: person 1")

        def by_person_drawn() -> bool:
            v, heat = _heat_now(wb)
            warm = np.flatnonzero(heat >= HEAT_MIN)
            if wb.scene.voxels_shown != len(warm) or len(wb.scene.voxels.colors) != len(warm):
                return False
            layers, colors = v.map_layers[warm], np.asarray(wb.scene.voxels.colors, float)
            zero = layers[:, 0] >= layers[:, 1]  # person 0's voxels (a tie goes to the first column)
            return (zero.any() and (~zero).any() and _shades_of(colors[zero], person_color(v.layer_ids[0]))
                    and _shades_of(colors[~zero], person_color(v.layer_ids[1])))
        wait_for(by_person_drawn, 30, "the voxels in the people's colours")
        assert person_color(0) != person_color(1)
        dismiss_notifications(page, wait_s=2)
        page.screenshot(path=str(tmp_path / "heat-by-person.png"))

        both = wb.scene.voxels_shown
        box = _labelled(page, "1: person 1")
        assert box.is_checked() and _labelled(page, "0: Alex").is_checked()  # the roster's name
        box.click()
        wait_for(lambda: wb.scene.hidden_people == {1}, 20, "person 1's layer hidden")
        _, heat0 = _heat_now(wb, {1})
        only0 = int((heat0 >= HEAT_MIN).sum())
        assert 0 < only0 < both  # person 1's own voxels are not drawn
        wait_for(lambda: wb.scene.voxels_shown == only0, 30, lambda: f"{only0} voxels drawn, {wb.scene.voxels_shown}")
        assert _shades_of(wb.scene.voxels.colors, person_color(0))  # all person 0's
        vbox = _labelled(viewer, "1: person 1")
        wait_for(lambda: not vbox.is_checked(), 60, "the viewer's page to show the layer hidden")
        assert vbox.is_disabled()
        assert any("heat of person 1 hidden" in e.text for e in wb.session.events.newest_first(system=True))
        # a display choice: the engine's map still has person 1's heat, the team's heat is unchanged
        _, team = _heat_now(wb)
        assert int((team >= HEAT_MIN).sum()) == both and wb.session.engine.thermal.people == [0, 1]
        viewer.screenshot(path=str(tmp_path / "viewer-hidden.png"))

        # the subject-left alert of several people, as the engine raises it, through the session's own path
        # (hand-built, with the OOI stage off: the workbench's run of duo-search-room made no discovery on this
        # machine, and an alert at a random moment would cover the controls above with its modal)
        from hpt4m.ooi.events import Alert, InstanceInfo, PersonMissed

        b = {n: InstanceInfo(n, "green_bottle", [0.0, 0.0, 0.0], "3/4", number=n) for n in (1, 2, 3, 4)}
        wb.session.engine_alert(Alert(31.0, 930, lost_s=1.0, cls="green_bottle", undiscovered=(b[4],),
                                      never_attended=(PersonMissed(0, (b[2], b[4])), PersonMissed(1, (b[1], b[4])))),
                                wb.session.latest.result)
        assert wb.session.alert.missed == ("Alex never attended: green_bottle #2, green_bottle #4",
                                           "person 1 never attended: green_bottle #1, green_bottle #4")
        for p in (page, viewer):  # the controller's page and the viewer's
            banner = p.locator("#alert-missed")
            banner.wait_for()
            text = banner.inner_text()
            assert "Alex never attended: green_bottle #2, green_bottle #4" in text, text
            assert "person 1 never attended: green_bottle #1, green_bottle #4" in text, text
        log = page.locator("#events-trial")
        wait_for(lambda: "Alex never attended: green_bottle #2" in log.inner_text(), 60, "the alert in the events log")
        viewer.screenshot(path=str(tmp_path / "viewer-alert.png"))
        browser.close()
