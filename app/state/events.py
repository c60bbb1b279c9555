"""The workbench's event log: OOI map events (hpt4m.ooi.events) and its own notices as readable lines."""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass

from hpt4m.ooi.events import Alert, Discovery, OOIEvent, TypeFound


@dataclass
class Event:
    t: float  # source time, seconds
    kind: str  # "discovery", "alert", "info"
    text: str


class EventLog:
    """The last `keep` events (discoveries, alerts), newest first."""

    def __init__(self, keep: int = 10) -> None:
        self._events: deque[Event] = deque(maxlen=keep)
        self._lock = threading.Lock()

    def add(self, t: float, kind: str, text: str) -> None:
        with self._lock:
            self._events.append(Event(float(t), kind, text))

    def newest_first(self) -> list[Event]:
        with self._lock:
            return list(reversed(self._events))

    def as_markdown(self) -> str:
        """One line per event, newest first: "`  12.3 s` discovered green_bottle #2 (2/3)"; alerts in bold.
        (No emoji: headless and minimal browsers lack the font.)"""
        ev = self.newest_first()
        if not ev:
            return "_no events yet_"
        return "  \n".join(f"`{e.t:6.1f} s` " + (f"**alert: {e.text}**" if e.kind == "alert" else e.text) for e in ev)


def event_line(event: OOIEvent) -> tuple[float, str, str]:
    """An OOI map event (hpt4m.ooi.events) -> (t seconds, kind, one readable line).

    kind is "discovery", "alert" or "info"; the line reads like "discovered green_bottle #2 (2/3)".
    """
    t = float(event.t)
    if isinstance(event, Discovery):
        i = event.instance
        return t, "discovery", f"discovered {i.cls} {i.label} ({i.discovered})"
    if isinstance(event, TypeFound):
        return t, "info", f"object type: {event.cls}" + (f" (was {event.previous})" if event.previous else "")
    if isinstance(event, Alert):
        left = ", ".join(u.label for u in event.undiscovered)
        return t, "alert", f"subject lost for {event.lost_s:.1f} s; {event.cls} {left} undiscovered"
    rest = ", ".join(f"{k} {v}" for k, v in event.to_dict().items() if k not in ("event", "t", "frame"))
    return t, "info", f"{event.event.replace('_', ' ')}{': ' + rest if rest else ''}"
