"""hpt4m.ooi.frontiers: seen-but-never-reached cells, their clusters and coverage, on hand-built clouds of 1 m cells."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.ooi.frontiers import FrontierMap


def cells(*xs, y=0, z=0, per_cell=3) -> np.ndarray:
    """A cloud with `per_cell` points inside each 1 m cell (x, y, z) for x in xs."""
    offs = np.linspace(0.2, 0.8, per_cell)
    return np.array([[x + o, y + o, z + o] for x in xs for o in offs])


def test_coverage_and_the_one_frontier_of_a_row_half_reached():
    fm = FrontierMap(cell=1.0, min_cells=1, min_seen=2)
    fm.add_reached(cells(0, 1))
    res = fm.frontiers(cells(0, 1, 2, 3, 4))
    assert (res.n_seen, res.n_reached) == (5, 2) and res.coverage_percent == pytest.approx(40.0)
    (f,) = res.frontiers
    assert f.n_cells == 3 and f.percent_of_view == pytest.approx(60.0)
    assert np.allclose(f.centroid_world, [3.5, 0.5, 0.5]) and np.allclose(f.extent, [3.0, 1.0, 1.0])


def test_frontiers_largest_first_and_small_ones_dropped():
    fm = FrontierMap(cell=1.0, min_cells=2, min_seen=1)
    fm.add_reached(cells(3))
    res = fm.frontiers(cells(0, 1, 2, 4, 5, 6, 7, 9))  # open: 0-2, 4-7 and the lone cell 9
    assert [f.n_cells for f in res.frontiers] == [4, 3]
    assert np.allclose(res.frontiers[0].centroid_world, [6.0, 0.5, 0.5])
    assert res.n_seen == 8 and res.n_reached == 0 and res.coverage_percent == 0.0  # cell 3 was reached, not seen


def test_a_cell_seen_once_is_forgotten_one_seen_twice_is_remembered():
    fm = FrontierMap(cell=1.0, min_cells=1, min_seen=2)
    fm.frontiers(cells(0, 1, 2))
    assert fm.frontiers(cells(0)).n_seen == 1  # 1 and 2 seen in one update only: depth noise, not the room
    fm.reset()
    for _ in range(2):
        fm.frontiers(cells(0, 1, 2))
    res = fm.frontiers(cells(0))  # the camera has turned away from 1 and 2: still part of the room
    assert res.n_seen == 3 and [f.n_cells for f in res.frontiers] == [3]


def test_reached_cells_are_remembered_after_they_cool():
    fm = FrontierMap(cell=1.0, min_cells=1, min_seen=1)
    fm.add_reached(cells(0))
    fm.add_reached(np.zeros((0, 3)))  # nothing warm this frame
    fm.add_reached(None)
    res = fm.frontiers(cells(0, 1))
    assert res.n_reached == 1 and res.coverage_percent == pytest.approx(50.0)


def test_full_coverage_has_no_frontiers_and_no_cloud_no_coverage():
    fm = FrontierMap(cell=1.0, min_cells=1, min_seen=1)
    fm.add_reached(cells(0, 1, y=2))
    res = fm.frontiers(cells(0, 1, y=2))
    assert res.coverage_percent == 100.0 and res.frontiers == []
    for empty in (None, np.zeros((0, 3))):
        r = fm.frontiers(empty)
        assert r.coverage_percent == 0.0 and r.frontiers == [] and r.n_seen == 0


def test_diagonal_cells_join_one_frontier():
    fm = FrontierMap(cell=0.5, min_cells=1, min_seen=1)
    pts = np.array([[0.1, 0.1, 0.1], [0.6, 0.6, 0.6], [1.1, 1.1, 1.1]])  # cells (0,0,0), (1,1,1), (2,2,2)
    (f,) = fm.frontiers(pts).frontiers
    assert f.n_cells == 3 and np.allclose(f.centroid_world, [0.75, 0.75, 0.75]) and np.allclose(f.extent, [1.5] * 3)


@settings(max_examples=100, deadline=None)
@given(st.sets(st.integers(0, 15), min_size=1, max_size=16), st.sets(st.integers(0, 15), max_size=16))
def test_coverage_is_the_share_of_seen_cells_reached(seen, reached):
    fm = FrontierMap(cell=1.0, min_cells=1, min_seen=1)
    fm.add_reached(cells(*sorted(reached)) if reached else None)
    res = fm.frontiers(cells(*sorted(seen)))
    hit = seen & reached
    assert res.n_seen == len(seen) and res.n_reached == len(hit)
    assert res.coverage_percent == pytest.approx(100.0 * len(hit) / len(seen))
    assert sum(f.n_cells for f in res.frontiers) == len(seen - reached)
    assert sum(f.percent_of_view for f in res.frontiers) == pytest.approx(100.0 - res.coverage_percent)
    # one frontier per run of consecutive open cells along the row
    open_ = sorted(seen - reached)
    runs = sum(1 for i, x in enumerate(open_) if i == 0 or open_[i - 1] != x - 1)
    assert len(res.frontiers) == runs
