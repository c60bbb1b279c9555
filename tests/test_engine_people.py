"""The engine with several people (issue 24): the simulator's people as the thermal map's layers, and the
operator's merges (people.roster same_as) applied before every output."""

from __future__ import annotations

import numpy as np

from hpt4m.config import load_config
from hpt4m.engine import Engine
from tests.helpers import synthetic_frames


def _run(overrides: dict, n: int = 20):
    cfg = load_config(overrides={"thermal": {"pose": "truth"}, "ooi": {"stage": False}, **overrides})
    frames = synthetic_frames("duo-search-room", start=45, n=n, width=320, height=240)
    with Engine(cfg) as engine:
        results = [engine.step(f) for f in frames]
        return results, engine.thermal.people, [len(engine.thermal.layer_voxels(p)[1]) for p in engine.thermal.people]


def test_truth_people_heat_their_own_layers():
    results, layers, warm = _run({})
    assert [p.id for p in results[-1].track.people] == [0, 1] and layers == [0, 1]
    assert all(w > 20 for w in warm)  # both searchers look at their own bottles from 1 s on


def test_a_merge_puts_two_ids_under_one():
    results, layers, warm = _run({"people": {"roster": [{"id": 1, "same_as": 0}]}})
    assert all([p.id for p in r.track.people] == [0] for r in results) and layers == [0]


def test_the_result_carries_each_person_s_layer_and_rois():
    """Each frame's result: voxel_layers (a column per person, the rows of voxel_heat, their max the team's heat),
    and per-person ROIs cut from each one's own layer (each searcher dwells on their own bottle by now)."""
    results, layers, _ = _run({})
    last = results[-1]
    assert last.layer_ids == [0, 1] and last.voxel_layers.shape == (len(last.voxel_heat), 2)
    assert np.allclose(last.voxel_layers.max(axis=1), last.voxel_heat)
    rois = last.person_rois
    assert set(rois) == {0, 1} and rois[0] and rois[1]
    a, b = rois[0][0].centroid_world, rois[1][0].centroid_world
    assert np.linalg.norm(a - b) > 0.3  # two bottles, not one ROI twice
