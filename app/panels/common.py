"""GUI controls bound to live parameters: the role check, the error under the control, and for numbers a form
that applies only on submit (its Apply button, or Enter in one of its boxes).

viser sends a number box's value at every keystroke (typing 0.5 sends 0, then 0.5), and a slider's typed box
cannot be told from a drag, so no typed number may be applied as it comes: where keystrokes reach the server
seconds apart, a pause is no sign that typing is done. A ParamForm is viser's form (GuiApi.add_form, whose
native <form> submits on Enter): its controls only edit a pending value, shown as pending under them, and
submitting applies every pending value of the form at once, each validated; a refused one is shown under its
control and left in the box as typed, never overwritten.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Callable, Optional

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost

REFUSED_STYLE = "color:#c92a2a"
PENDING_STYLE = "color:#e8590c"


class BoundControl:
    """handle <-> session.live[path], on one client's page, applied at once (dropdowns, checkboxes). A read-only
    viewer's change is refused and the control set back; a rejected value shows in a line under its control."""

    def __init__(self, host: "PanelHost", gui: Any, path: str, handle: Any, label: str, *, gated: list) -> None:
        self.host, self.path, self.handle, self.label = host, path, handle, label
        self.live = host.session.live
        self.error = gui.add_markdown("", visible=False)
        self.closed = False  # its page has gone: nothing may be sent to it any more
        handle.on_update(self._on_update)
        gated.append(handle)

    def _on_update(self, event) -> None:
        if not self.host.allowed(event, self.label):
            if event.client is not None:  # a viewer's: set back (none: set from Python, do not loop back)
                self.handle.value = self.live.get(self.path)
            return
        self.apply(self.handle.value, event.client.client_id)

    def apply(self, value: Any, client_id: Optional[int]) -> bool:
        """set_param with this client's name; the error (if any) under the control. True when accepted."""
        err = self.host.session.set_param(self.path, value, who=self.host.who(client_id), label=self.label)
        self.set_error(err)
        if err:
            self.handle.value = self.live.get(self.path)
        return err is None

    def set_error(self, err: Optional[str]) -> None:
        if err:
            self.error.content = f"<span style='{REFUSED_STYLE}'>**{self.label}: refused:** {err}</span>"
            self.error.visible = True
        elif self.error.visible:
            self.error.visible = False

    def show(self, value: Any) -> None:
        """An accepted change (from anyone) shown here."""
        if not self.closed and self.handle.value != value:
            self.handle.value = value


class FormControl(BoundControl):
    """A number (box or slider) in a ParamForm: its edits stay pending until the form is submitted.

    `shown` is the live value the control last showed; the control is pending while its value differs from it.
    A change from elsewhere (Python, another controller) updates the box only when it is not being edited."""

    def __init__(self, form: "ParamForm", gui: Any, path: str, handle: Any, label: str, *, gated: list) -> None:
        self.form = form
        super().__init__(form.host, gui, path, handle, label, gated=gated)
        self.shown = handle.value

    def _on_update(self, event) -> None:
        if not self.host.allowed(event, self.label):
            if event.client is not None:  # a viewer's (its control is disabled, should one get through): set back
                self.handle.value = self.shown
            return  # none: set from Python (show, a normalised value), nothing pending
        self.form.refresh_hint()

    @property
    def pending(self) -> bool:
        return self.handle.value != self.shown

    def show(self, value: Any) -> None:
        with self.form.lock:
            if self.closed:
                return
            if not self.pending and self.handle.value != value:
                self.handle.value = value  # not being edited: follow the live value
            self.shown = value  # being edited: the box keeps what is typed, still pending against the new value
            self.form.refresh_hint()

    def submit(self, client_id: Optional[int]) -> bool:
        """Apply the pending value (validated); a refused one stays in the box with its error. True if accepted
        or nothing was pending."""
        if not self.pending:
            self.set_error(None)
            return True
        value = self.handle.value
        err = self.host.session.set_param(self.path, value, who=self.host.who(client_id), label=self.label)
        self.set_error(err)
        if err:
            return False
        self.shown = applied = self.live.get(self.path)
        if applied != value:  # normalised by the schema (an int, say): show what was applied
            self.handle.value = applied
        return True


class ParamForm:
    """A viser form of number controls that apply together on submit: Apply, or Enter in one of its boxes.

    Use as a context; add the controls with number()/slider(), which it binds to live parameters."""

    def __init__(self, host: "PanelHost", gui: Any, label: str, gated: list) -> None:
        self.host, self.gui, self.label, self.gated = host, gui, label, gated
        self.controls: dict[str, FormControl] = {}
        # one edit at a time: keystrokes, submits and live changes come on viser's pool and the engine's threads
        # (reentrant: a submit's set_param calls show() back on the same thread)
        self.lock = threading.RLock()
        self.form = gui.add_form(label)
        self._ctx = None
        self.hint = None
        self.apply = None

    def __enter__(self) -> "ParamForm":
        self._ctx = self.form.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.hint = self.gui.add_markdown("", visible=False)
        self.apply = self.gui.add_button("Apply")
        self.form.__exit__(*exc)
        self.gated.append(self.apply)
        self.apply.on_click(self._on_submit)
        self.form.on_submit(self._on_submit)

    def slider(self, path: str, label: str, *, unit: str = "", **kw) -> FormControl:
        shown = kw.pop("shown_label", label)
        control = self._bind(path, label, self.gui.add_slider(shown, **kw))
        self.gated.append(ReadOnlyTwin(self.gui, control.handle, label, unit))  # a viewer's line in its place
        return control

    def number(self, path: str, label: str, **kw) -> FormControl:
        return self._bind(path, label, self.gui.add_number(kw.pop("shown_label", label), **kw))

    def _bind(self, path: str, label: str, handle: Any) -> FormControl:
        self.controls[path] = c = FormControl(self, self.gui, path, handle, label, gated=self.gated)
        return c

    def refresh_hint(self) -> None:
        """'typed, not applied: Heat rate 0.5 (now 1.0)' under the controls while anything is pending."""
        with self.lock:
            self._refresh_hint()

    def _refresh_hint(self) -> None:
        if self.hint is None:
            return
        pending = [c for c in self.controls.values() if c.pending]
        if not pending:
            if self.hint.visible:
                self.hint.visible = False
            return
        what = ", ".join(f"{c.label} {c.handle.value:g} (now {c.shown:g})" for c in pending)
        self.hint.content = (f"<span style='{PENDING_STYLE}'>**typed, not applied:** {what}. "
                             f"Press Enter or Apply.</span>")
        self.hint.visible = True

    def _on_submit(self, event) -> None:
        """Apply every pending value of the form (Enter or Apply from a controller; a viewer is refused)."""
        if event.client is None:  # the server's own form.submit() echo
            return
        if not self.host.allowed(event, f"{self.label}: Apply"):
            return
        cid = event.client.client_id
        with self.lock:
            ok = all([c.submit(cid) for c in self.controls.values()])  # every control, even after a refused one
            self.refresh_hint()
        if ok:
            self.form.submit()  # clears the form's own 'unsubmitted changes' mark on the page

    def close(self) -> None:
        for c in self.controls.values():
            c.closed = True


class ReadOnlyTwin:
    """A slider as a viewer sees it: a line of text with its value, in the slider's place.

    A disabled viser slider draws its thumb at the left end while its fill shows the value, and its typed box
    beside it cannot be disabled (viser's Slider has no prop for it), so it looks editable: a viewer's page
    shows this line instead of the slider, and the controller's the slider. Lives in the `gated` list, where
    ClientPanels.set_control swaps the two and ClientPanels.update keeps the text on the slider's value."""

    def __init__(self, gui: Any, handle: Any, label: str, unit: str = "") -> None:
        self.handle, self.label, self.unit = handle, label, unit
        self.text = gui.add_html("", visible=False)
        self._shown: Any = None
        self.controls = True  # this page controls the trial: the slider shows, not the text
        self.applicable = True  # the slider belongs on the page at all (no Frame slider for a live source)

    def set_control(self, controls: bool) -> None:
        self.controls = controls
        self._show()

    def set_applicable(self, applicable: bool) -> None:
        self.applicable = applicable
        self._show()

    def _show(self) -> None:
        slider, text = self.controls and self.applicable, (not self.controls) and self.applicable
        if text:
            self.refresh(force=True)
        if self.handle.visible != slider:
            self.handle.visible = slider
        if self.text.visible != text:
            self.text.visible = text

    def refresh(self, force: bool = False) -> None:
        """The text follows the slider's value (only while it is shown, and only when it changed)."""
        value = self.handle.value
        if (self.text.visible or force) and value != self._shown:
            self._shown = value
            self.text.content = (f"<div class='read-only' style='font-size:0.85em;padding:2px 0.5em'>{self.label}: "
                                 f"<b>{value:g}</b>{' ' + self.unit if self.unit else ''} "
                                 "<span style='color:#868e96'>(read-only)</span></div>")


def bind_all(host: "PanelHost", controls: dict[str, BoundControl]) -> Callable[[], None]:
    """Every accepted change, whoever made it, shows in these controls; returns the function that unbinds them
    (their page has gone)."""
    def show(path: str, value: Any) -> None:
        if path in controls:
            controls[path].show(value)

    remove = host.session.live.on_change(show)

    def unbind() -> None:
        remove()
        for control in controls.values():
            control.closed = True
    return unbind
