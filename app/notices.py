"""What the session tells the operator, as viser notifications on every page: the subject-left alert (it stays
until closed on that page, and greets pages that connect later), discoveries, the camera lost and back, and a
seek's replay progress."""

from __future__ import annotations

from typing import Any, Callable, Optional

from hpt4m_app.session import Session, SessionListener


class PageNotices(SessionListener):
    """Notifications on the pages of `clients()` (client id -> viser client)."""

    def __init__(self, session: Session, clients: Callable[[], dict[int, Any]]) -> None:
        self.session = session
        self._clients = clients
        self._alert_text: Optional[str] = None  # the open alert, shown to clients that connect later
        self._alert_notes: dict[int, Any] = {}  # client id -> its open alert notification
        self._replay_notes: dict[int, Any] = {}

    def greet(self, client: Any) -> None:
        """A page that connects now sees what is open: the camera away, the alert."""
        if self.session.disconnected is not None:
            client.add_notification("Camera disconnected", f"{self.session.disconnected}. The map and OOIs are kept; "
                                    "the stream resumes when the camera is back.", color="red")
        if self._alert_text is not None:
            self._alert_notes[client.client_id] = self._alert_note(client, self._alert_text)

    def forget(self, client_id: int) -> None:
        self._alert_notes.pop(client_id, None)

    def notify(self, title: str, body: str, *, color: str = "blue", auto_close_seconds: Optional[float] = None) -> None:
        """A viser notification on every connected page."""
        for client in self._clients().values():
            try:
                client.add_notification(title, body, color=color, auto_close_seconds=auto_close_seconds)
            except Exception:  # a page closing meanwhile
                pass

    @staticmethod
    def _alert_note(client: Any, text: str) -> Any:
        return client.add_notification("Subject left: objects undiscovered", text + " (close to acknowledge)",
                                       color="red", with_close_button=True, auto_close_seconds=None)

    def alert(self, text: str) -> None:
        """The subject-left alert: a notification on every client that stays until it is closed there."""
        self._alert_text = text
        for cid, client in self._clients().items():
            old = self._alert_notes.pop(cid, None)
            if old is not None:
                old.remove()
            self._alert_notes[cid] = self._alert_note(client, text)

    def alert_cleared(self) -> None:
        self._alert_text = None
        for note in self._alert_notes.values():
            try:
                note.remove()
            except Exception:  # a client that has gone: nothing to remove
                pass
        self._alert_notes.clear()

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
