"""The OOI map of a search mission: the subject's object type, every instance of it, their states, events.

- Type: inferred over time from confident slice-search classifications during dwells (a run of searches
  naming the same class with a score >= `confident_score` for at least `dwell_time`). The evidence per
  class (accumulated score, confident dwells) is kept; the type is the class with the most accumulated
  score among those with enough dwells, so it changes when the evidence does.
- Instances: object candidates of the agent's own view, merged by world position and class, and the confident
  dwells of the subject on a class with no instance there (an object the view cannot separate, e.g. a flat tool
  half hidden behind another: it sits at the attended hot cluster's centre); each has a class
  (its accumulated votes) and a state: `undiscovered` (blue), `current` (red: holding most of the subject's hot slice
  now), `discovered` (green: was current for at least `dwell_time` in one run), with first-seen and
  discovery times and the total time it was current.
- Events (hpt4m.ooi.events dataclasses, one JSON line each by to_dict()): TypeFound (ooi_type), Discovery
  (instance_discovered), Alert (subject_lost: the subject has been out of view for `lost_alert_after` while
  instances are undiscovered).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Union

import numpy as np
from numpy.typing import NDArray

from .candidates import Candidate
from .classify import BACKGROUND
from .events import Alert, Discovery, InstanceInfo, OOIEvent, PersonMissed, TypeFound, instance_name
from .slice_search import SliceSearchResult

UNDISCOVERED, CURRENT, DISCOVERED = "undiscovered", "current", "discovered"
STATE_COLORS = {CURRENT: (230, 40, 40), DISCOVERED: (40, 190, 70), UNDISCOVERED: (50, 100, 235)}
"""OOI instance state -> RGB, the one state palette (the thesis: red current, green discovered, blue undiscovered)."""
TABLE_COLUMNS = ("id", "number", "cls", "x", "y", "z", "state", "first_seen_s", "discovered_s", "dwell_s", "score",
                 "discovered_by")


@dataclass
class MapParams:
    """Knobs of the OOI map (the stage fills them from OOIConfig)."""

    confident_score: float = 0.5  # a search result counts as evidence at or above this score
    dwell_time: float = 1.0  # s, a confident run / a current run this long is a dwell / a discovery
    dwell_gap: float = 0.5  # s, a run survives gaps up to this long
    type_min_dwells: int = 1  # confident dwells a class needs before it can be the type
    candidate_min_score: float = 0.5  # candidates scoring less (or background) make no instance
    instance_radius: float = 0.3  # m, a candidate this close to an instance of its class is that instance
    instance_overlap: float = 0.1  # m, ... this close to an instance of any class is that instance
    dwell_instances: bool = True  # a confident dwell with no instance of its class there makes one
    current_radius: float = 0.15  # m, hot-slice voxels this close to an instance can be its
    current_share: float = 0.25  # the instance holding the largest share of the hot slice's heat, at least this, is current
    lost_alert_after: float = 3.0  # s without a head pose before the alert


@dataclass
class TypeEvidence:
    """Evidence that one class is the subject's object type."""

    score: float = 0.0  # accumulated score of confident search results during dwells
    dwells: int = 0  # confident dwells
    last_t: float = 0.0  # s, latest evidence

    def to_dict(self) -> dict:
        return {"score": round(self.score, 4), "dwells": self.dwells, "last_t": round(self.last_t, 3)}


@dataclass
class Instance:
    """One object of the agent's view, with its discovery state.

    Two names: `id`, unique in the map over every class in order of first sighting (the data's key: attention.csv's
    current_id, the metrics), and `number`, what every human-facing output shows as `name` "CLASS #N" (the
    workbench, alerts and events, instances.csv, MCAP, video, report). The number rule: N is 1-based within the
    class, given once, in order of first sighting, the first time the map numbers the instance as that class (the
    candidate pass or the dwell that made it), and never changed. An instance whose votes later move it to another
    class gets that class's next number the first time it is numbered as it, and keeps its old one for the old
    class, so a "CLASS #N" once shown always names the same instance and no two instances share one (a class's
    numbers may then have a gap).
    """

    id: int  # unique in the map, in order of first sighting, over every class (the data's key)
    position_world: NDArray[np.float64]  # (3,) metres, running mean of its candidates' centroids
    votes: dict[str, float] = field(default_factory=dict)  # summed candidate class scores
    n_seen: int = 0  # candidate passes that found it
    first_seen: float = 0.0  # s
    discovered_at: Optional[float] = None  # s, when its current run reached the dwell time
    dwell_total: float = 0.0  # s, total time current
    is_current: bool = False
    last_current: Optional[float] = None  # s, when anyone last attended it
    # per searcher (None: the one subject; several people: their ids): the length of their current run on it, and
    # when they last attended it (s)
    person_run: dict[Optional[int], float] = field(default_factory=dict)
    person_last: dict[Optional[int], float] = field(default_factory=dict)
    numbers: dict[str, int] = field(default_factory=dict)  # class -> its number as that class, given once (OOIMap._number)
    origin: str = "view"  # "view": a candidate pass found it; "dwell": the subject's confident dwell made it
    discovered_by: Optional[int] = None  # several people: whose attention discovered it (None: one person)
    # several people: seconds each person had it as their own current (their layer's hot slice; see
    # OOIMap.update_people_attention); a person it lists has attended it
    attended_by: dict[int, float] = field(default_factory=dict)

    @property
    def number(self) -> int:
        """What the operator sees: 1..n among the map's instances of its class (0 until the map numbers it)."""
        return self.numbers.get(self.cls, 0)

    @property
    def label(self) -> str:
        """"#2": its number for the operator (the ids are shared by every class, so a four-bottle scene would show
        bottles #9, #10, #12 beside the cups and boxes the candidate passes also found)."""
        return f"#{self.number or self.id}"

    @property
    def name(self) -> str:
        """"green_bottle #2": the one way every output names it for a person (instance_name)."""
        return instance_name(self.cls, self.number or self.id)

    @property
    def cls(self) -> str:
        """Its class: the most votes other than background (background when it has no other)."""
        votes = {c: s for c, s in self.votes.items() if c != BACKGROUND}
        return max(votes, key=votes.get) if votes else BACKGROUND

    @property
    def score(self) -> float:
        """Mean score of its class over the passes that saw it."""
        return self.votes.get(self.cls, 0.0) / max(self.n_seen, 1)

    @property
    def state(self) -> str:
        if self.is_current:
            return CURRENT
        return DISCOVERED if self.discovered_at is not None else UNDISCOVERED

    def row(self) -> dict:
        x, y, z = (round(float(a), 3) for a in self.position_world)
        return {"id": self.id, "number": self.number, "cls": self.cls, "x": x, "y": y, "z": z, "state": self.state,
                "first_seen_s": round(self.first_seen, 3),
                "discovered_s": None if self.discovered_at is None else round(self.discovered_at, 3),
                "discovered_by": self.discovered_by,
                "dwell_s": round(self.dwell_total, 3), "score": round(self.score, 4)}


@dataclass
class _Run:
    """One searcher's run of confident slice searches on one class (a dwell once it lasts dwell_time). Several people
    each have their own: two people dwelling on two bottles at once are two dwells, not a run broken at every
    search."""

    cls: Optional[str] = None  # None: no run
    start: float = 0.0  # s
    last: float = 0.0  # s, its latest confident search
    scores: list[float] = field(default_factory=list)
    where: list[NDArray] = field(default_factory=list)  # the attended clusters' centres of its searches
    counted: bool = False  # it has counted as a dwell


class OOIMap:
    """Type inference, instances and their states, and the event log of one search mission."""

    def __init__(self, params: MapParams = MapParams()) -> None:
        self.p = params
        self.evidence: dict[str, TypeEvidence] = {}
        self.ooi_type: Optional[str] = None
        self.instances_all: list[Instance] = []
        self.events: list[OOIEvent] = []
        self._runs: dict[Optional[int], _Run] = {}  # per searcher (SliceSearchResult.person; None: one subject)
        self._passes = 0  # candidate passes merged so far
        self._pending: list[tuple[str, NDArray, float, float]] = []  # dwells before the first pass: (cls, where, score, t)
        self._lost_since: Optional[float] = None
        self._alerted = False
        self._next_id = 0
        self._next_number: dict[str, int] = {}  # class -> the last number given to an instance of it

    # ------------------------------------------------------------ type
    def add_search(self, res: SliceSearchResult) -> None:
        """Feed one slice-search result (in frame order) into the type evidence: into its searcher's run
        (res.person), the evidence being the team's."""
        t, c, s = res.timestamp, res.best_class, res.best_score
        confident = c is not None and s >= self.p.confident_score
        run = self._runs.setdefault(res.person, _Run())
        if run.cls is not None:
            # a dwell is on one place: a confident search centred more than instance_radius off the run's median
            # ends the run as a class change does, or a glance from one bottle to the next would add up to one
            # dwell, and the dwell instance at its median would sit in the empty space between them
            moved = (confident and res.where is not None and bool(run.where)
                     and float(np.linalg.norm(res.where - np.median(np.stack(run.where), axis=0)))
                     > self.p.instance_radius)
            if t - run.last > self.p.dwell_gap or (confident and c != run.cls) or moved:
                run.cls = None  # the run ended
            elif not confident:
                return  # a short unconfident gap does not end the run
        if not confident:
            return
        if run.cls is None:
            run = self._runs[res.person] = _Run(c, t)
        run.last = t
        run.scores.append(s)
        if res.where is not None:
            run.where.append(res.where)
        if not run.counted and t - run.start >= self.p.dwell_time:
            ev = self.evidence.setdefault(c, TypeEvidence())
            ev.dwells += 1
            ev.score += float(sum(run.scores))
            ev.last_t = t
            run.counted = True
            self._update_type(t, res.frame_index)
            if self.p.dwell_instances and run.where:
                # the median centre: a search or two of the run may have caught the heat still on the last object
                self._dwell_instance(c, np.median(np.stack(run.where), axis=0), float(np.mean(run.scores)), t)
        elif run.counted:
            ev = self.evidence[c]
            ev.score += s
            ev.last_t = t
            self._update_type(t, res.frame_index)

    def _update_type(self, t: float, frame_index: int) -> None:
        ok = {c: e for c, e in self.evidence.items() if e.dwells >= self.p.type_min_dwells}
        if not ok:
            return
        best = max(ok, key=lambda c: ok[c].score)
        if best != self.ooi_type:
            prev, self.ooi_type = self.ooi_type, best
            self.events.append(TypeFound(_t(t), int(frame_index), cls=best, previous=prev,
                                         evidence={c: e.to_dict() for c, e in self.evidence.items()}))

    # ------------------------------------------------------------ instances
    def _dwell_instance(self, cls: str, where: NDArray, score: float, t: float) -> None:
        """A confident dwell on `cls` at `where` (3,) world: a new instance there when the map has none of `cls`
        within instance_radius and none of any class within instance_overlap (the agent's view missed the object).
        Before the first candidate pass the dwell waits for it, so that a pass still running does not find its
        objects already taken by dwells."""
        if self._passes == 0:
            self._pending.append((cls, where, score, t))
            return
        if self._match(where, cls) is not None:
            return
        self._new_instance(where, t, votes={cls: score}, n_seen=1, origin="dwell")
        self._number()

    def _new_instance(self, position: NDArray, t: float, **fields) -> Instance:
        """A new instance at `position` (3,) world, first seen at t, with the next id."""
        inst = Instance(self._next_id, np.asarray(position, dtype=np.float64).copy(), first_seen=t, **fields)
        self._next_id += 1
        self.instances_all.append(inst)
        return inst

    def add_candidates(self, candidates: list[Candidate], t: float) -> None:
        """Merge one pass of classified candidates into the instances (by world position), then the dwells that
        waited for the first pass."""
        for cand in candidates:
            c, s = cand.best
            if c is None or s < self.p.candidate_min_score or cand.scores.get(BACKGROUND, 0.0) > s:
                continue
            inst = self._match(cand.position_world, c)
            if inst is None:
                inst = self._new_instance(cand.position_world, t)
            else:
                k = inst.n_seen
                inst.position_world = (inst.position_world * k + cand.position_world) / (k + 1)
            inst.n_seen += 1
            for cc, ss in cand.scores.items():
                inst.votes[cc] = inst.votes.get(cc, 0.0) + float(ss)
        self._number()
        self._passes += 1
        pending, self._pending = self._pending, []
        for args in pending:
            self._dwell_instance(*args)

    def _number(self) -> None:
        """Give every instance with no number as its current class that class's next number, in order of first
        sighting; numbers already given never change (the rule in Instance's docstring)."""
        for inst in self.instances_all:
            c = inst.cls
            if c != BACKGROUND and c not in inst.numbers:
                inst.numbers[c] = self._next_number[c] = self._next_number.get(c, 0) + 1

    def _match(self, pos: NDArray, cls: str) -> Optional[Instance]:
        """The instance a candidate of class `cls` at `pos` belongs to: the nearest within instance_overlap (the same
        spot, whatever its class: one object classified differently by two passes), else the nearest of its own class
        within instance_radius (objects a hand's breadth apart on a cluttered table stay apart)."""
        if not self.instances_all:
            return None
        d = np.array([float(np.linalg.norm(i.position_world - pos)) for i in self.instances_all])
        k = int(np.argmin(d))
        if d[k] <= self.p.instance_overlap:
            return self.instances_all[k]
        same = [j for j, i in enumerate(self.instances_all) if i.cls == cls and d[j] <= self.p.instance_radius]
        return self.instances_all[min(same, key=lambda j: d[j])] if same else None

    def attention_shares(self, hot_centres: Optional[NDArray], hot_heat: Optional[NDArray] = None) -> NDArray:
        """(instances,) share of the hot slice's heat (N voxels at (N, 3) world; equal weights without `hot_heat`)
        on each instance: every voxel goes to its nearest instance within current_radius, or to none."""
        n = len(self.instances_all)
        if hot_centres is None or len(hot_centres) == 0 or n == 0:
            return np.zeros(n)
        hot = np.asarray(hot_centres, dtype=np.float64)
        w = np.ones(len(hot)) if hot_heat is None else np.asarray(hot_heat, dtype=np.float64)
        pos = np.stack([i.position_world for i in self.instances_all])
        d2 = np.sum((hot[:, None, :] - pos[None, :, :]) ** 2, axis=2)
        k = np.argmin(d2, axis=1)
        near = d2[np.arange(len(hot)), k] <= self.p.current_radius ** 2
        total = float(w.sum())
        return np.bincount(k[near], weights=w[near], minlength=n) / total if total > 0 else np.zeros(n)

    def update_attention(self, hot_centres: Optional[NDArray], t: float, dt: float, frame_index: int = -1,
                         hot_heat: Optional[NDArray] = None) -> None:
        """Mark as current the instance holding the largest share of the hot slice's heat, when that is at least
        current_share (voxels (N, 3) world with their heat (N,); None/empty: none is current). One instance, by its
        share, not every instance near a hot voxel: a hot slice on one object of a cluster also covers part of its
        neighbours (a quarter of it, on a drill with a ball 20 cm away)."""
        self.update_people_attention({None: (hot_centres, hot_heat)}, t, dt, frame_index)

    def _attended(self, hot_centres: Optional[NDArray], hot_heat: Optional[NDArray]) -> Optional[Instance]:
        """The instance holding the largest share of a hot slice, when that is at least current_share."""
        shares = self.attention_shares(hot_centres, hot_heat)
        if not len(shares) or shares.max() < self.p.current_share:
            return None
        return self.instances_all[int(np.argmax(shares))]

    def update_people_attention(self, hots: dict[Optional[int], tuple[Optional[NDArray], Optional[NDArray]]], t: float,
                                dt: float, frame_index: int = -1) -> None:
        """update_attention for each searcher: {person id: (their hot slice's centres, heat)} (several people: each
        one's own layer; None: the one subject's map). An instance is current while anyone attends it, and is
        discovered when one person's own run on it reaches dwell_time (two people glancing at it in turns do not
        add up to a discovery); `discovered_by` is that person, and attended_by the time each one spent on it."""
        current: dict[int, list[Optional[int]]] = {}  # instance id -> the people attending it now
        for person, (centres, heat) in hots.items():
            inst = self._attended(centres, heat)
            if inst is not None:
                current.setdefault(inst.id, []).append(person)
                if person is not None:
                    inst.attended_by[person] = inst.attended_by.get(person, 0.0) + dt
        for inst in self.instances_all:
            people = current.get(inst.id)
            inst.is_current = people is not None
            if people is None:
                continue
            if inst.last_current is not None and t - inst.last_current <= self.p.dwell_gap:
                inst.dwell_total += t - inst.last_current
            inst.last_current = t
            for person in people:
                last = inst.person_last.get(person)
                inst.person_run[person] = 0.0 if last is None or t - last > self.p.dwell_gap else \
                    inst.person_run.get(person, 0.0) + t - last
                inst.person_last[person] = t
                if inst.discovered_at is None and inst.person_run[person] >= self.p.dwell_time:
                    inst.discovered_at, inst.discovered_by = t, person
                    if inst.cls == self.ooi_type:
                        self.events.append(Discovery(_t(t), int(frame_index), instance=self._inst_info(inst),
                                                     by=person))

    def _inst_info(self, inst: Instance) -> InstanceInfo:
        return InstanceInfo(inst.id, inst.cls, [round(float(a), 3) for a in inst.position_world],
                            f"{self.n_discovered}/{len(self.instances)}", number=inst.number)

    # ------------------------------------------------------------ subject
    def update_subject(self, present: bool, t: float, frame_index: int = -1,
                       participants: Optional[list[int]] = None) -> None:
        """Whether the subject's head is tracked now (several people: anyone's); raises the alert once per
        absence. participants: several people, the ids the alert lists what each never attended for."""
        self._last_t = t
        if present:
            self._lost_since, self._alerted = None, False
            return
        if self._lost_since is None:
            self._lost_since = t
        if not self._alerted and t - self._lost_since >= self.p.lost_alert_after and self.ooi_type is not None:
            left = [i for i in self.instances if i.discovered_at is None]
            if left:
                self._alerted = True
                missed = tuple(PersonMissed(pid, tuple(self._inst_info(i) for i in self.instances
                                                       if pid not in i.attended_by)) for pid in participants or ())
                self.events.append(Alert(_t(t), int(frame_index), lost_s=round(t - self._lost_since, 3),
                                         cls=self.ooi_type, undiscovered=tuple(self._inst_info(i) for i in left),
                                         never_attended=missed))

    @property
    def lost_for(self) -> float:
        """Seconds the subject has been out of view at the last update (0 when present)."""
        return 0.0 if self._lost_since is None else max(self._last_t - self._lost_since, 0.0)

    @property
    def alert(self) -> bool:
        return self._alerted

    # ------------------------------------------------------------ results
    @property
    def instances(self) -> list[Instance]:
        """Instances of the subject's type ([] while the type is unknown)."""
        return [i for i in self.instances_all if self.ooi_type is not None and i.cls == self.ooi_type]

    @property
    def n_discovered(self) -> int:
        return sum(i.discovered_at is not None for i in self.instances)

    def table(self) -> list[dict]:
        """One row per instance of the type: id, number, cls, x, y, z (world, m), state, first_seen_s, discovered_s, dwell_s."""
        return [i.row() for i in self.instances]

    def to_csv(self, path: Union[str, Path, None] = None) -> str:
        """The instance table as CSV text (written to `path` when given)."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=TABLE_COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in self.table():
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
        if path is not None:
            Path(path).write_text(buf.getvalue())
        return buf.getvalue()

    _last_t = 0.0


def _t(t: float) -> float:
    """An event's time: seconds rounded to ms (as events.jsonl has always held it)."""
    return round(float(t), 3)
