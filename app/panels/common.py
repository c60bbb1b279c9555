"""One GUI control bound to one live parameter: the role check, settle-then-apply, the error under the control."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Callable, Optional

from hpt4m_app.state.settle import Settle

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost


class BoundControl:
    """handle <-> session.live[path], on one client's page. settle: apply once the value stops changing (number
    boxes, sliders); else at once (dropdowns, checkboxes). A read-only viewer's change is refused and the
    control set back; a rejected value shows in a line right under its control."""

    def __init__(self, host: "PanelHost", gui: Any, path: str, handle: Any, label: str, *, settle: bool,
                 gated: list) -> None:
        self.host, self.path, self.handle, self.label = host, path, handle, label
        self.live = host.session.live
        self.error = gui.add_markdown("", visible=False)
        self.settle = Settle(self._apply) if settle else None
        self.closed = False  # its page has gone: nothing may be sent to it any more
        handle.on_update(self._on_update)
        gated.append(handle)

    def _on_update(self, event) -> None:
        if not self.host.allowed(event, self.label):
            if event.client is not None:  # a viewer's: set back (none: set from Python, do not loop back)
                self.handle.value = self.live.get(self.path)
            return
        cid = event.client.client_id
        if self.settle is not None:
            self.settle.push(self.handle.value, cid)
        else:
            self._apply(self.handle.value, cid)

    def _apply(self, value: Any, client_id: Optional[int]) -> None:
        err = self.host.session.set_param(self.path, value, who=self.host.who(client_id), label=self.label)
        if err:
            self.error.content = f"<span style='color:#c92a2a'>**{self.label}: rejected:** {err}</span>"
            self.error.visible = True
            self.handle.value = self.live.get(self.path)
        elif self.error.visible:
            self.error.visible = False

    def show(self, value: Any) -> None:
        """An accepted change (from anyone) shown here; while the user is typing in this very box, once they stop
        (a change that came meanwhile, from Python or the token's new controller, must not stay hidden)."""
        if self.settle is not None and self.settle.editing:
            later = threading.Timer(self.settle.delay_s, self._show_live)
            later.daemon = True
            later.start()
            return
        if self.handle.value != value:
            self.handle.value = value

    def _show_live(self) -> None:
        if not (self.host.stopped or self.closed):  # a stopped server's, or a gone page's, handles cannot send
            self.show(self.live.get(self.path))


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
