"""What the session tells the operator on every page: the subject-left alert as a modal across the view (it stays,
whatever playback does, until someone who controls the trial acknowledges it, and greets pages that connect
later), and as notifications: discoveries, the camera lost and back, a seek's replay progress."""

from __future__ import annotations

import html
from typing import Any, Callable, Optional

from hpt4m_app.session import OpenAlert, Session, SessionListener
from hpt4m_app.state.coloring import ALERT_COLOR

ALERT_HEX = "#%02x%02x%02x" % ALERT_COLOR


def alert_html(alert: OpenAlert) -> str:
    """The alert modal's body: what the engine said, the objects nobody discovered, and (several people) per
    participant what they never attended."""
    flagged = "".join(f"<li><b>{html.escape(label)}</b></li>" for label, _ in alert.flagged)
    missed = "".join(f"<li>{html.escape(line)}</li>" for line in alert.missed)
    return (f"<div id='alert-banner' style='border-left:6px solid {ALERT_HEX};padding:4px 10px;"
            f"background:#fff0f6'><div style='color:{ALERT_HEX};font-weight:700;font-size:1.15em'>"
            "The subject left the view with objects undiscovered</div>"
            f"<div>{html.escape(alert.text)}</div>"
            + (f"<div style='margin-top:4px'>Left undiscovered (pulsing in 3D):<ul>{flagged}</ul></div>"
               if flagged else "")
            + (f"<div id='alert-missed' style='margin-top:4px'>Per participant:<ul>{missed}</ul></div>"
               if missed else "") + "</div>")


class PageNotices(SessionListener):
    """Notifications on the pages of `clients()` (client id -> viser client)."""

    def __init__(self, session: Session, clients: Callable[[], dict[int, Any]],
                 acknowledge: Callable[[Any], None]) -> None:
        """acknowledge(client): that client pressed the alert's Acknowledge button."""
        self.session = session
        self._clients = clients
        self._acknowledge = acknowledge
        self._alert_notes: dict[int, Any] = {}  # client id -> its open alert modal
        self._replay_notes: dict[int, Any] = {}

    def greet(self, client: Any) -> None:
        """A page that connects now sees what is open: the camera away, the alert."""
        if self.session.disconnected is not None:
            client.add_notification("Camera disconnected", f"{self.session.disconnected}. The map and OOIs are kept; "
                                    "the stream resumes when the camera is back.", color="red")
        if self.session.alert is not None:
            self._alert_notes[client.client_id] = self._alert_modal(client)

    def forget(self, client_id: int) -> None:
        self._alert_notes.pop(client_id, None)

    def close_alert(self, client_id: int) -> None:
        """Close one page's alert modal (a viewer who has seen it; the alert stays open for the others)."""
        modal = self._alert_notes.pop(client_id, None)
        if modal is not None and not modal.closed:
            modal.close()

    def notify(self, title: str, body: str, *, color: str = "blue", auto_close_seconds: Optional[float] = None) -> None:
        """A viser notification on every connected page."""
        for client in self._clients().values():
            try:
                client.add_notification(title, body, color=color, auto_close_seconds=auto_close_seconds)
            except Exception:  # a page closing meanwhile
                pass

    def _alert_modal(self, client: Any) -> Any:
        """The open alert across this page's view, with the objects nobody discovered, until acknowledged."""
        with client.gui.add_modal("Subject left: objects undiscovered") as modal:
            client.gui.add_html(alert_html(self.session.alert))
            ack = client.gui.add_button("Acknowledge", color="pink")

        @ack.on_click
        def _(event) -> None:
            self._acknowledge(event.client if event.client is not None else client)
        return modal

    def alert(self, text: str) -> None:
        """The subject-left alert: a modal on every page that stays until acknowledged."""
        for cid, client in self._clients().items():
            self.close_alert(cid)
            self._alert_notes[cid] = self._alert_modal(client)

    def alert_cleared(self) -> None:
        for cid in list(self._alert_notes):
            try:
                self.close_alert(cid)
            except Exception:  # a page that has gone: nothing to close
                self._alert_notes.pop(cid, None)

    def discovered(self, text: str) -> None:
        self.notify("Discovered", text, color="green", auto_close_seconds=4.0)

    def notice(self, title: str, body: str, color: str, seconds: Optional[float]) -> None:
        self.notify(title, body, color=color, auto_close_seconds=seconds)

    def replay(self, start: int, target: int, at: Optional[int]) -> None:
        """A seek's replay: a progress notification on every page while it runs."""
        if at is None:
            for note in self._replay_notes.values():
                note.remove()
            self._replay_notes.clear()
        elif at == start:
            self._replay_notes = {cid: c.add_notification("Seeking", f"replaying frames {start}-{target} to rebuild "
                                                          "the map", loading=True, with_close_button=False)
                                  for cid, c in self._clients().items()}
        else:
            for note in self._replay_notes.values():
                note.body = f"replaying frame {at} of {target} ({100 * (at - start) // max(1, target - start)}%)"
