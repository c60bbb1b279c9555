"""Bridges: consumers of a Session beside the browser, that publish what the engine finds to a lab's own tools
(Foxglove's WebSocket protocol in foxglove.py, ROS 2 over DDS in ros2.py).

A bridge is a SessionListener the workbench (or any program on a Session) starts once the session is open (before
its engine thread, so that it hears every frame; `Workbench.bridges`) and closes before the session stops. It hears
every stepped frame on the engine thread, so it only hands the frame to its own sender (keeping the newest) and
returns: a slow or stalled subscriber never paces the engine. It counts what it had to drop, so the user can be
told.
"""

from __future__ import annotations

from hpt4m_app.session import Session, SessionListener


class Bridge(SessionListener):
    """A consumer that publishes a session's results. `start(session)` binds and begins publishing (raising
    HPT4MError with a clear message when it cannot, e.g. a port in use); `close()` stops and frees everything."""

    name = "bridge"

    def start(self, session: Session) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def status(self) -> str:
        """One line for the status panel and the log: where it publishes, to how many, what it dropped."""
        return self.name
