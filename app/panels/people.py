"""The "People" folder (several people, issue 24): everyone tracked so far, each with their colour, name, role and
whether they are in view now, and the operator's controls to name a person, mark them participant or bystander,
and merge two ids that are one person. Every change goes into people.roster (the engine applies the merges, the
team metrics leave bystanders out) and into the events log. Under "Heat shown", a checkbox per person with a heat
layer draws or hides their heat (a display choice, one for every page like the Display folder's layers: only the
controller changes it; the engine's map and results are untouched)."""

from __future__ import annotations

import dataclasses
import html
from typing import TYPE_CHECKING, Any, Optional

from hpt4m.config import ROLES, PersonEntry
from hpt4m_app.state.coloring import person_color

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost
    from hpt4m_app.state.views import View

NAME_MAX = 40  # characters of a person's name
NOBODY = "—"  # the dropdowns' option while nobody has been tracked


def clean_name(text: str) -> str:
    """A name as typed, without control characters or surrounding space, at most NAME_MAX characters."""
    return "".join(c for c in str(text) if c.isprintable()).strip()[:NAME_MAX]


class PeoplePanel:
    def __init__(self, host: "PanelHost", gui, gated: list) -> None:
        self.host = host
        self.seen: dict[int, bool] = {}  # id -> tracked in the latest frame, for everyone tracked this run
        with gui.add_folder("People", expand_by_default=False):
            self.table = gui.add_html(self._table_html())
            self.person = gui.add_dropdown("Person", options=(NOBODY,), initial_value=NOBODY)
            self.name = gui.add_text("Name", initial_value="")
            self.role = gui.add_dropdown("Role", options=ROLES, initial_value=ROLES[0])
            self.apply = gui.add_button("Apply to person")
            self.merge_from = gui.add_dropdown("Merge id", options=(NOBODY,), initial_value=NOBODY)
            self.merge_into = gui.add_dropdown("into id", options=(NOBODY,), initial_value=NOBODY)
            self.merge = gui.add_button("Merge")
            self.feedback = gui.add_markdown("", visible=False)
            # show/hide of each person's heat layer (a display choice for every page, as the Display folder's
            # layers): a checkbox per person with a layer, added as they come; hidden while there are none
            self.heat_folder = gui.add_folder("Heat shown", visible=False)
        self.gui, self.gated = gui, gated
        self.heat_boxes: dict[int, Any] = {}  # person id -> their layer's checkbox
        gated.extend([self.person, self.name, self.role, self.apply, self.merge_from, self.merge_into, self.merge])

        @self.person.on_update
        def _(_) -> None:  # the chosen person's current name and role into the boxes
            pid = self._offered(self.person.value)
            if pid is not None:
                roster = self._people()
                e = roster.entry(pid)
                self.name.value = e.name if e is not None else ""
                self.role.value = roster.role(pid)

        @self.apply.on_click
        def _(event) -> None:
            if self.host.allowed(event, "People"):
                self._apply(event)

        @self.merge.on_click
        def _(event) -> None:
            if self.host.allowed(event, "People"):
                self._merge(event)

    # ------------------------------------------------------------ the roster
    def _people(self):
        return self.host.session.live.config().people

    def _offered(self, value: Any) -> Optional[int]:
        """The id a dropdown's value names, when it is one this panel offered (a browser may send anything)."""
        try:
            pid = int(value)
        except (TypeError, ValueError):
            return None
        return pid if pid in self.seen else None

    def _say(self, text: str, error: bool = False) -> None:
        color = "#c92a2a" if error else "#2b8a3e"
        self.feedback.content = f"<span style='color:{color}'>{html.escape(text)}</span>"
        self.feedback.visible = True

    def _store(self, entries: list[PersonEntry], log: str, event: Any) -> None:
        session = self.host.session
        # as plain data: the parameter store validates it as a config file's roster (and builds the entries)
        err = session.set_param("people.roster", [dataclasses.asdict(e) for e in entries])
        if err is not None:
            self._say(err, error=True)
            return
        session.events.add(session.now(), "info", f"{self.host.who(event.client.client_id)}: {log}")
        self._say(log)
        self.refresh()

    def _apply(self, event: Any) -> None:
        pid = self._offered(self.person.value)
        role = self.role.value
        if pid is None or role not in ROLES:
            self._say(f"choose a person tracked so far and a role ({', '.join(ROLES)})", error=True)
            return
        name = clean_name(self.name.value)
        roster = self._people()
        old = roster.entry(pid) or PersonEntry(id=pid)
        new = dataclasses.replace(old, name=name, role=role)
        if new == old and roster.entry(pid) is not None:
            self._say(f"person {pid}: nothing changed")
            return
        entries = [new if e.id == pid else e for e in roster.roster] + ([] if roster.entry(pid) else [new])
        what = [f"named {name!r}" if name != old.name else "", f"marked {role}" if role != old.role else ""]
        self._store(entries, f"person {pid} " + " and ".join(w for w in what if w) if any(what)
                    else f"person {pid} kept", event)

    def _merge(self, event: Any) -> None:
        a, b = self._offered(self.merge_from.value), self._offered(self.merge_into.value)
        if a is None or b is None or a == b:
            self._say("choose two different people tracked so far: the id to merge, and the one it is", error=True)
            return
        roster = self._people()
        if roster.resolve(b) == a:
            self._say(f"person {b} is already merged into {a}: merging {a} into {b} would go round", error=True)
            return
        old = roster.entry(a) or PersonEntry(id=a)
        new = dataclasses.replace(old, same_as=b)
        entries = [new if e.id == a else e for e in roster.roster] + ([] if roster.entry(a) else [new])
        self._store(entries, f"person {a} merged into person {b} (one person: their rows and heat go under {b})",
                    event)

    # ------------------------------------------------------------ display
    def update(self, view: "View") -> None:
        """The people of the latest frame: new ids join the dropdowns, the table says who is in view."""
        track = view.track
        now = {p.id: p.pose is not None for p in (track.people if track is not None else [])}
        if track is not None and not track.people and track.pose is not None:
            now = {0: True}  # one person: they are person 0
        new = set(now) - set(self.seen)
        for pid in self.seen:
            self.seen[pid] = now.get(pid, False)
        self.seen.update(now)
        if new:
            options = tuple(str(p) for p in sorted(self.seen))
            for dd in (self.person, self.merge_from, self.merge_into):
                keep = dd.value if dd.value in options else options[0]
                dd.options = options
                dd.value = keep
        if view.layer_ids:
            self._add_heat_boxes(view.layer_ids)
        self.refresh()

    def refresh(self) -> None:
        content = self._table_html()
        if self.table.content != content:
            self.table.content = content
        roster = self._people()
        for pid, box in self.heat_boxes.items():
            label = self._heat_label(pid, roster)
            if box.label != label:
                box.label = label

    # ------------------------------------------------------------ show/hide of each person's heat
    @staticmethod
    def _heat_label(pid: int, roster: Any) -> str:
        return f"{pid}: {roster.name(pid)}"

    def _add_heat_boxes(self, ids: list[int]) -> None:
        """A checkbox for each person in `ids` (a heat layer's) who has none yet; greyed out as this page's other
        controls are (a viewer's page)."""
        new = [pid for pid in ids if pid not in self.heat_boxes]
        if not new:
            return
        roster = self._people()
        with self.heat_folder:
            for pid in new:
                box = self.gui.add_checkbox(self._heat_label(pid, roster),
                                            initial_value=pid not in self.host.scene.hidden_people,
                                            disabled=self.apply.disabled,
                                            hint="Draw this person's heat (a display choice: the map is unchanged)")
                self.heat_boxes[pid] = box
                self.gated.append(box)

                @box.on_update
                def _(event, pid=pid, box=box) -> None:
                    if not self.host.allowed(event, "Heat shown"):
                        if event.client is not None:  # a viewer's: set back
                            box.value = pid not in self.host.scene.hidden_people
                        return
                    self.host.show_person(pid, box.value, client_id=event.client.client_id)
        if not self.heat_folder.visible:
            self.heat_folder.visible = True

    def show_person(self, pid: int, on: bool) -> None:
        """A change from any page shown on this one."""
        box = self.heat_boxes.get(pid)
        if box is not None and box.value != on:
            box.value = on

    def _table_html(self) -> str:
        roster = self._people()
        ids = sorted(set(self.seen) | {e.id for e in roster.roster})
        if not ids:
            return "<div id='people-table' style='font-size:0.8em;color:#868e96'>nobody tracked yet</div>"
        rows = []
        for pid in ids:
            into = roster.resolve(pid)
            r, g, b = person_color(into)
            where = "in view" if self.seen.get(pid) else "not in view"
            note = f" → merged into {into}" if into != pid else ""
            rows.append(f"<tr><td><span style='display:inline-block;width:0.8em;height:0.8em;background:rgb({r},{g},{b});"
                        f"border-radius:50%'></span> {pid}</td><td>{html.escape(roster.name(pid))}</td>"
                        f"<td>{roster.role(pid)}</td><td>{where}{html.escape(note)}</td></tr>")
        return ("<table id='people-table' style='font-size:0.8em;width:100%'><tr><th>id</th><th>name</th><th>role</th>"
                "<th>now</th></tr>" + "".join(rows) + "</table>")


def build(host: "PanelHost", gui, gated: list) -> PeoplePanel:
    return PeoplePanel(host, gui, gated)
