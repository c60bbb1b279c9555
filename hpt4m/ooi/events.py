"""The events an OOI map raises during a search mission, as dataclasses.

`to_dict()` gives one events.jsonl line's object: {"event": NAME, "t", "frame", ...}; an instance is named by its
`id` (the data's key) and its `number` (what a person sees as "CLASS #N", instance_name). Readers (the workbench,
the evaluations) use the attributes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, ClassVar, Iterable, Optional


def instance_name(cls: str, number: int) -> str:
    """"green_bottle #2": how every output names an instance for a person (its class, then its number in the class:
    Instance.number, given once and never changed)."""
    return f"{cls} #{number}"


@dataclass(frozen=True)
class InstanceInfo:
    """An instance as an event names it."""

    id: int
    cls: str
    position: list[float]  # world frame, metres, rounded to mm
    discovered: str  # "2/3": discovered instances of the type / all of them, when the event was raised
    number: int = 0  # what the operator sees: 1..n among the instances of its class (Instance.number); 0 = none

    @property
    def label(self) -> str:
        """"#2": its number for the operator (the map-wide id where it has none)."""
        return f"#{self.number or self.id}"

    @property
    def name(self) -> str:
        """"green_bottle #2", as every output names it (instance_name)."""
        return instance_name(self.cls, self.number or self.id)

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "number": self.number, "cls": self.cls, "position": self.position,
                "discovered": self.discovered}


@dataclass(frozen=True)
class OOIEvent:
    """What every event holds: when, and at which frame."""

    event: ClassVar[str] = ""  # its name in events.jsonl
    t: float  # source time, seconds, rounded to ms
    frame: int  # frame index (-1: not known)

    def _info(self) -> dict[str, Any]:
        return {}

    def to_dict(self) -> dict[str, Any]:
        return {"event": self.event, "t": self.t, "frame": self.frame, **self._info()}


@dataclass(frozen=True)
class TypeFound(OOIEvent):
    """The subject's inferred object type became `cls` (from `previous`, None at the first)."""

    event: ClassVar[str] = "ooi_type"
    cls: str = ""
    previous: Optional[str] = None
    evidence: dict[str, dict] = field(default_factory=dict)  # per class: TypeEvidence.to_dict()

    def _info(self) -> dict[str, Any]:
        return {"cls": self.cls, "previous": self.previous, "evidence": self.evidence}


@dataclass(frozen=True)
class Discovery(OOIEvent):
    """An instance of the type was attended long enough to count as discovered."""

    event: ClassVar[str] = "instance_discovered"
    instance: InstanceInfo = InstanceInfo(-1, "", [], "")
    by: Optional[int] = None  # several people: the person whose attention made it (the most heat there); None: one

    def _info(self) -> dict[str, Any]:
        return {**self.instance.to_dict(), **({} if self.by is None else {"by": self.by})}


@dataclass(frozen=True)
class PersonMissed:
    """Several people: the instances of the type one participant never attended (their own heat never made one
    their current), by the time of an alert."""

    person: int  # their id (people.roster names it)
    instances: tuple[InstanceInfo, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"person": self.person, "instances": [i.to_dict() for i in self.instances]}


@dataclass(frozen=True)
class Alert(OOIEvent):
    """The subject was lost for `lost_s` seconds while instances of the type were still undiscovered (several
    people: the last participant left; `never_attended` then lists, per participant, what they never attended)."""

    event: ClassVar[str] = "subject_lost"
    lost_s: float = 0.0
    cls: str = ""
    undiscovered: tuple[InstanceInfo, ...] = ()
    never_attended: tuple[PersonMissed, ...] = ()  # several people, one per participant, in id order; () for one

    def _info(self) -> dict[str, Any]:
        return {"alert": True, "lost_s": self.lost_s, "cls": self.cls,
                "undiscovered": [i.to_dict() for i in self.undiscovered],
                **({"never_attended": [m.to_dict() for m in self.never_attended]} if self.never_attended else {})}


def events_jsonl(events: Iterable[OOIEvent]) -> str:
    """events.jsonl text: one JSON object per line, as `hpt4m process` and `eval search` write it."""
    return "".join(json.dumps(e.to_dict(), default=float) + "\n" for e in events)
