"""The workbench's event log: OOI map events (hpt4m.ooi.events) and its own notices as readable lines.

Two streams: trial events (discoveries, the object type, alerts: what an operator watches) and system
messages (seeks, map resets, parameter changes, recordings, errors). Trial events are grouped by run: a
new run starts at the first frame, after each loop, seek or source switch, so an old loop's alert never
reads as a new one. Each entry has its source time (seconds into the source) and its wall time.
"""

from __future__ import annotations

import html
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any, Optional

from hpt4m.ooi.events import Alert, Discovery, OOIEvent, TypeFound

TRIAL_KINDS = ("discovery", "alert", "info")
SYSTEM_KINDS = ("system", "error")


@dataclass
class Event:
    t: float  # source time, seconds
    kind: str  # trial: "discovery", "alert", "info"; system: "system", "error"; "run": a run separator
    text: str
    wall: float = 0.0  # time.time() when logged
    run: int = 0  # the run it belongs to

    @property
    def is_system(self) -> bool:
        return self.kind in SYSTEM_KINDS


class EventLog:
    """The last `keep` trial events and the last `keep` system messages, with run separators."""

    def __init__(self, keep: int = 500) -> None:
        self._trial: deque[Event] = deque(maxlen=keep)
        self._system: deque[Event] = deque(maxlen=keep)
        self._lock = threading.Lock()
        self.run = 0
        self.version = 0  # bumped at every change: panels redraw only when it moved

    def add(self, t: float, kind: str, text: str, wall: Optional[float] = None) -> Event:
        e = Event(float(t), kind, text, time.time() if wall is None else wall, self.run)
        with self._lock:
            (self._system if e.is_system else self._trial).append(e)
            self.version += 1
        return e

    def new_run(self, why: str, t: float = 0.0, wall: Optional[float] = None) -> None:
        """Start a new run (first frame, loop, seek, new source): a separator line in the trial events."""
        with self._lock:
            self.run += 1
            self._trial.append(Event(float(t), "run", f"run {self.run}: {why}",
                                     time.time() if wall is None else wall, self.run))
            self.version += 1

    def newest_first(self, system: bool = False) -> list[Event]:
        """Trial events (with run separators), or the system messages, newest first."""
        with self._lock:
            return list(reversed(self._system if system else self._trial))

    def as_markdown(self, system: bool = False) -> str:
        """One line per event, newest first: "`  12.3 s` discovered green_bottle #2 (2/3)"; alerts in bold.
        (No emoji: headless and minimal browsers lack the font.)"""
        ev = [e for e in self.newest_first(system) if e.kind != "run"]
        if not ev:
            return "_no events yet_"
        return "  \n".join(f"`{e.t:6.1f} s` " + (f"**alert: {e.text}**" if e.kind == "alert" else e.text) for e in ev)

    def as_html(self, system: bool = False) -> str:
        """The log as HTML rows, newest first: source time, wall time, text; a rule per run separator."""
        rows = []
        for e in self.newest_first(system):
            wall = time.strftime("%H:%M:%S", time.localtime(e.wall))
            text = html.escape(e.text)
            if e.kind == "run":
                rows.append(f'<div class="ev-run" style="border-top:2px solid #868e96;margin:4px 0 2px;'
                            f'font-weight:600;color:#495057">{text} <span style="color:#868e96">· {wall}</span></div>')
                continue
            style = {"alert": "color:#c92a2a;font-weight:700", "discovery": "color:#2b8a3e",
                     "error": "color:#c92a2a"}.get(e.kind, "")
            label = "alert: " if e.kind == "alert" else ""
            rows.append(f'<div class="ev-{e.kind}" style="{style}"><code>{e.t:6.1f} s</code> '
                        f'<span style="color:#868e96;font-size:0.85em">{wall}</span> {label}{text}</div>')
        return "".join(rows) or '<div style="color:#868e96"><i>no events yet</i></div>'


def scroll_box(inner: str, height_px: int, box_id: str) -> str:
    """HTML of a fixed-height, scrollable box: the panel below it never moves as the content grows."""
    return (f'<div id="{box_id}" style="height:{height_px}px;overflow-y:auto;font-size:0.8em;line-height:1.35;'
            f'border:1px solid #dee2e6;border-radius:4px;padding:2px 4px;box-sizing:border-box">{inner}</div>')


def person_name(person: int, people: Any = None) -> str:
    """How the workbench names a tracked person: the roster's name (people: hpt4m.config.PeopleConfig), else
    "person N"."""
    return people.name(person) if people is not None else f"person {person}"


def never_attended_lines(alert: Alert, people: Any = None) -> list[str]:
    """Several people: "Alex never attended: green_bottle #3, green_bottle #4", one per participant the alert
    lists (in id order) who missed something; [] for one person."""
    return [f"{person_name(m.person, people)} never attended: {', '.join(i.name for i in m.instances)}"
            for m in alert.never_attended if m.instances]


def event_line(event: OOIEvent, people: Any = None) -> tuple[float, str, str]:
    """An OOI map event (hpt4m.ooi.events) -> (t seconds, kind, one readable line).

    kind is "discovery", "alert" or "info"; the line reads like "discovered green_bottle #2 (2/3)", with several
    people "... by Alex" (people: the roster, hpt4m.config.PeopleConfig, that names them; None: "person N").
    """
    t = float(event.t)
    if isinstance(event, Discovery):
        i = event.instance
        by = "" if event.by is None else f" by {person_name(event.by, people)}"
        return t, "discovery", f"discovered {i.name} ({i.discovered}){by}"
    if isinstance(event, TypeFound):
        return t, "info", f"object type: {event.cls}" + (f" (was {event.previous})" if event.previous else "")
    if isinstance(event, Alert):
        left = ", ".join(u.name for u in event.undiscovered)
        return t, "alert", "; ".join([f"subject lost for {event.lost_s:.1f} s", f"{left} undiscovered"]
                                     + never_attended_lines(event, people))
    rest = ", ".join(f"{k} {v}" for k, v in event.to_dict().items() if k not in ("event", "t", "frame"))
    return t, "info", f"{event.event.replace('_', ' ')}{': ' + rest if rest else ''}"
