"""duo-search-room (issue 24), with the simulator's poses and markerless (the face tracker, both people): the team's
type, who found what and when, the joint attention on the shared bottle, and the bottle nobody found, against the
scene's intended looks."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hpt4m_app.cli import build_parser

# configs/scenes/duo-search-room.yaml's header (with truth poses person 0 is alex, 1 blake; the tracker's ids are
# its own: alex is whoever looked at bottle_a)
FIRST = {("alex", "bottle_a"): 1.00, ("alex", "bottle_shared"): 7.33, ("blake", "bottle_b"): 1.00,
         ("blake", "bottle_shared"): 16.33}
JOINT = (16.33, 21.33)


@pytest.mark.slow
@pytest.mark.timeout(1200)  # 1170 frames: 2-3 min quiet, 5+ min on a loaded 2-core machine (markerless)
@pytest.mark.parametrize("pose", ["truth", "face"])
def test_duo_search_room_team_metrics_against_the_intended_looks(tmp_path, pose):
    out = tmp_path / "duo"
    argv = ["process", "synthetic:duo-search-room", "--out", str(out), "--pose", "truth" if pose == "truth" else "tracked"]
    if pose == "face":
        (tmp_path / "face.yaml").write_text("tracker:\n  kind: face\n")
        argv = ["--config", str(tmp_path / "face.yaml")] + argv
    args = build_parser().parse_args(argv)
    assert args._run(args) == 0
    meta = json.loads((out / "trial.json").read_text())
    assert meta["ooi_type"] == "green_bottle"
    bottles = [i for i in meta["instances"] if i["cls"] == "green_bottle"]
    truth = {o["name"]: np.array(o["position_world"]) for o in meta["truth_objects"]}
    # each bottle is one instance within 15 cm of it: precision = recall = 1
    by_name = {}
    for name, pos in truth.items():
        near = [i for i in bottles if np.linalg.norm(np.array([i["x"], i["y"], i["z"]])[:2] - pos[:2]) < 0.15]
        assert len(near) == 1, (name, near)
        by_name[name] = near[0]["id"]
    assert len(bottles) == len(truth)
    states = {i["id"]: i["state"] for i in bottles}
    assert states[by_name["bottle_missed"]] == "undiscovered"
    assert all(states[by_name[n]] in ("discovered", "current") for n in ("bottle_a", "bottle_b", "bottle_shared"))

    team = meta["team"]
    reach = {r["id"]: r for r in team["instances"]}
    (alex,) = reach[by_name["bottle_a"]]["attended_by"]
    (blake,) = reach[by_name["bottle_b"]]["attended_by"]
    assert alex != blake and {alex, blake} == {p["person"] for p in team["people"]}
    if pose == "truth":
        assert (alex, blake) == (0, 1)
    assert reach[by_name["bottle_shared"]]["reach"] == 1.0 and reach[by_name["bottle_shared"]]["first_attender"] == alex
    assert reach[by_name["bottle_missed"]]["reach"] == 0.0
    found_by = {i["id"]: i["discovered_by"] for i in bottles}  # the person with the most heat on it then
    assert (found_by[by_name["bottle_a"]], found_by[by_name["bottle_b"]]) == (alex, blake)
    assert found_by[by_name["bottle_missed"]] is None
    people = {p["person"]: {r["id"]: r for r in p["instances"]} for p in team["people"]}
    ids = {"alex": alex, "blake": blake}
    for (who, bottle), t_first in FIRST.items():
        got = people[ids[who]][by_name[bottle]]["first_attention_s"]
        assert got is not None and abs(got - t_first) <= 0.5, (who, bottle, got, t_first)
    # both are in view for the first 30 s (then they walk out): each tracked on >= 95% of those frames
    in_view = {p: [] for p in (alex, blake)}
    with open(out / "people.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            if int(r["index"]) < 900 and int(r["person"]) in in_view:
                in_view[int(r["person"])].append(r["tracked"] == "1")
    assert all(sum(v) >= 0.95 * 900 for v in in_view.values()), {p: sum(v) for p, v in in_view.items()}

    # the subject-left alert when both have left: the bottle nobody found, and what each one never attended
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    (alert,) = [e for e in events if e["event"] == "subject_lost"]
    assert 35.5 <= alert["t"] <= 38.0 and [i["id"] for i in alert["undiscovered"]] == [by_name["bottle_missed"]]
    missed = {m["person"]: {i["id"] for i in m["instances"]} for m in alert["never_attended"]}
    assert missed == {alex: {by_name["bottle_b"], by_name["bottle_missed"]},
                      blake: {by_name["bottle_a"], by_name["bottle_missed"]}}
    (ep,) = [e for e in team["joint_attention"] if e["id"] == by_name["bottle_shared"]]
    assert ep["people"] == sorted([alex, blake])
    assert abs(ep["start_s"] - JOINT[0]) <= 0.5 and abs(ep["start_s"] + ep["duration_s"] - JOINT[1]) <= 0.5
    assert not [e for e in team["joint_attention"] if e["id"] != by_name["bottle_shared"]]

    # trials.csv: a row per person and instance, with that person's figures and the instance's reach
    from hpt4m.metrics import trial_rows

    rows = trial_rows("duo", out)
    assert len(rows) == 2 * len(meta["instances"]) and {r["person"] for r in rows} == {alex, blake}
    shared = [r for r in rows if r["instance_id"] == by_name["bottle_shared"]]
    assert [r["reach"] for r in shared] == [1.0, 1.0] and {r["first_attender"] for r in shared} == {alex}
    assert {r["person"]: r["first_attention_s"] for r in shared} == {
        p: people[p][by_name["bottle_shared"]]["first_attention_s"] for p in (alex, blake)}

    # the report: the team section, a lane per person, the joint-attention band and table
    from hpt4m.report.html import render_report

    page = render_report(out)
    assert "<h2>Team</h2>" in page and f"person {alex}" in page and f"person {blake}" in page
    assert "joint: green_bottle" in page
    assert page.count("<h3>Joint attention</h3>") == 1 and "100%" in page  # the shared bottle's reach
