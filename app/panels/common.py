"""One GUI control bound to one live parameter: the role check, settle-then-apply, the error under the control."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Optional

from hpt4m_app.state.settle import Settle

if TYPE_CHECKING:
    from hpt4m_app.workbench import Workbench


class BoundControl:
    """handle <-> wb.live[path]. settle: apply once the value stops changing (number boxes, sliders); else at once
    (dropdowns, checkboxes). A read-only viewer's change is refused and the control set back; a rejected value
    shows in a line right under its control."""

    def __init__(self, wb: "Workbench", path: str, handle: Any, label: str, *, settle: bool) -> None:
        self.wb, self.path, self.handle, self.label = wb, path, handle, label
        self.error = wb.server.gui.add_markdown("", visible=False)
        self.settle = Settle(self._apply) if settle else None
        handle.on_update(self._on_update)
        wb.gate(handle)

    def _on_update(self, event) -> None:
        if not self.wb.allowed(event, self.label):
            if event.client is not None:  # a viewer's: set back (none: set from Python, do not loop back)
                self.handle.value = self.wb.live.get(self.path)
            return
        cid = event.client.client_id
        if self.settle is not None:
            self.settle.push(self.handle.value, cid)
        else:
            self._apply(self.handle.value, cid)

    def _apply(self, value: Any, client_id: Optional[int]) -> None:
        err = self.wb.set_param(self.path, value, client_id=client_id, label=self.label)
        if err:
            self.error.content = f"<span style='color:#c92a2a'>**{self.label}: rejected:** {err}</span>"
            self.error.visible = True
            self.handle.value = self.wb.live.get(self.path)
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
        if not self.wb.stopped:  # a stopped server's handles cannot send
            self.show(self.wb.live.get(self.path))


def bind_all(wb: "Workbench", controls: dict[str, BoundControl]) -> None:
    """Every accepted change, whoever made it, shows in every client's control."""
    def show(path: str, value: Any) -> None:
        if path in controls:
            controls[path].show(value)

    wb.live.on_change(show)
