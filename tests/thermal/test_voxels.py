"""hpt4m.thermal.voxels: voxel keys, centres, 26-connected labels and the hash-table store, by known answers and round trips."""

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hpt4m.thermal.voxels import (VoxelStore, column_keys, coords_to_keys, keys_to_centres, keys_to_coords, label_voxels,
                                  point_keys)

PROPS = settings(max_examples=150, deadline=None)
LIMIT = 1 << 20  # coordinates pack within -2**20 .. 2**20 - 1 voxels of the origin

coord = st.integers(-LIMIT, LIMIT - 1)
coords3 = st.tuples(coord, coord, coord)
sizes = st.sampled_from([0.005, 0.02, 0.05, 0.1, 0.25, 1.0])
metres = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)


# known answers ----------------------------------------------------------------------------------------------

def test_a_point_lands_in_the_cell_below_it_on_every_axis():
    keys = point_keys([[0.05, -0.05, 0.15], [0.0, 0.0, 0.0], [-0.0001, 0.1, 0.2999]], 0.1)
    assert keys_to_coords(keys).tolist() == [[0, -1, 1], [0, 0, 0], [-1, 1, 2]]
    assert np.allclose(keys_to_centres(keys, 0.1), [[0.05, -0.05, 0.15], [0.05, 0.05, 0.05], [-0.05, 0.15, 0.25]])


def test_keys_are_non_negative_and_ordered_x_then_y_then_z():
    c = np.array([[-LIMIT, -LIMIT, -LIMIT], [0, 0, 0], [0, 0, 1], [0, 1, -5], [1, -9, -9], [LIMIT - 1] * 3])
    k = coords_to_keys(c)
    assert k.dtype == np.int64 and (k >= 0).all() and k[0] == 0
    assert (np.diff(k) > 0).all()  # the rows above are in lexicographic order


def test_points_beyond_the_key_range_clip_to_its_edge():
    k = point_keys([[1e9, -1e9, 0.0]], 1.0)
    assert keys_to_coords(k).tolist() == [[LIMIT - 1, -LIMIT, 0]]
    assert np.array_equal(column_keys(np.array([1e9]), np.array([-1e9]), np.array([0.0]), 1.0), k)


def test_label_voxels_joins_diagonal_neighbours_only():
    coords = np.array([[5, 5, 6], [0, 0, 0], [10, 0, 0], [1, 1, 1], [5, 5, 5], [12, 0, 0]])
    # 26-connected: (0,0,0)-(1,1,1) share a corner; (10,0,0) and (12,0,0) are two apart; labels in key order
    assert label_voxels(coords).tolist() == [1, 0, 2, 0, 1, 3]
    assert label_voxels(np.zeros((0, 3), np.int64)).shape == (0,)


def test_a_chain_folding_back_is_one_component():
    # a U-shaped chain: pointer jumping must carry the smallest root round the bend
    chain = [(x, 0, 0) for x in range(8)] + [(7, y, 0) for y in range(1, 6)] + [(x, 5, 0) for x in range(7)]
    labels = label_voxels(np.array(chain[::-1]))
    assert set(labels.tolist()) == {0}


# round trips ------------------------------------------------------------------------------------------------

@PROPS
@given(st.lists(coords3, min_size=1, max_size=20))
def test_coords_to_keys_round_trip(cs):
    c = np.array(cs, dtype=np.int64)
    assert np.array_equal(keys_to_coords(coords_to_keys(c)), c)


@PROPS
@given(st.lists(st.tuples(*[st.integers(-1000, 1000)] * 3), min_size=1, max_size=20), sizes)
def test_a_voxel_centre_maps_back_to_its_key(cs, vs):
    keys = coords_to_keys(np.array(cs))
    assert np.array_equal(point_keys(keys_to_centres(keys, vs), vs), keys)


@PROPS
@given(st.lists(st.tuples(metres, metres, metres), min_size=1, max_size=20), sizes)
def test_a_point_maps_to_the_key_whose_cell_holds_it(pts, vs):
    p = np.array(pts)
    lo = keys_to_coords(point_keys(p, vs)) * vs  # the cell's lower corner
    eps = 1e-9 * max(1.0, np.abs(p).max())
    assert (p >= lo - eps).all() and (p < lo + vs + eps).all()
    assert np.allclose(keys_to_centres(point_keys(p, vs), vs), lo + vs / 2)


@PROPS
@given(st.lists(st.tuples(*[st.integers(-500, 500)] * 3), min_size=1, max_size=20),
       st.lists(st.tuples(*[st.floats(0.05, 0.95)] * 3), min_size=20, max_size=20), sizes)
def test_column_keys_agree_with_point_keys(cs, frac, vs):
    p = (np.array(cs) + np.array(frac[: len(cs)])) * vs  # well inside their cells (column_keys works in float32)
    assert np.array_equal(column_keys(p[:, 0], p[:, 1], p[:, 2], vs), point_keys(p, vs))


def _components(coords: list[tuple[int, int, int]]) -> set[frozenset]:
    """Reference 26-connected components by breadth-first search."""
    todo, out = set(coords), set()
    while todo:
        seed = todo.pop()
        comp, q = {seed}, deque([seed])
        while q:
            x, y, z = q.popleft()
            for n in [(x + a, y + b, z + c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]:
                if n in todo:
                    todo.remove(n)
                    comp.add(n)
                    q.append(n)
        out.add(frozenset(comp))
    return out


@PROPS
@given(st.sets(st.tuples(*[st.integers(0, 5)] * 3), min_size=1, max_size=40))
def test_label_voxels_matches_a_breadth_first_search(cells):
    cs = sorted(cells)
    labels = label_voxels(np.array(cs))
    got = {frozenset(c for c, lab in zip(cs, labels) if lab == k) for k in set(labels.tolist())}
    assert got == _components(cs)
    assert sorted(set(labels.tolist())) == list(range(len(got)))


# the store --------------------------------------------------------------------------------------------------

def test_store_integrates_finds_and_keeps_the_last_color():
    s = VoxelStore(0.1, capacity=16)
    pts = np.array([[0.02, 0.03, 0.04], [0.04, 0.05, 0.06], [1.01, 0.0, 0.0]])
    keys = point_keys(pts, 0.1)
    colors = np.array([[10, 20, 30], [40, 50, 60], [7, 8, 9]], np.uint8)
    slots, grown = s.integrate(keys, colors, 2.5, xyz=(pts[:, 0], pts[:, 1], pts[:, 2]))
    assert not grown and len(s) == 2 and slots[0] == slots[1] != slots[2]
    assert np.array_equal(s.find(keys), slots) and s.find(point_keys([[5.0, 5.0, 5.0]], 0.1)).tolist() == [-1]
    assert s.color[slots[0]].tolist() == [40, 50, 60]  # the last point of a voxel wins
    assert s.last_seen[slots].tolist() == [2.5, 2.5, 2.5] and s.heat[slots].tolist() == [0.0, 0.0, 0.0]
    assert np.allclose(s.centres[slots[0]], [0.05, 0.05, 0.05])
    # the mean observed point, not the grid centre
    assert np.allclose(s.points(slots[:1]), [[0.03, 0.04, 0.05]], atol=1e-6)
    assert np.allclose(s.points(slots[2:]), [[1.01, 0.0, 0.0]], atol=1e-6)
    assert sorted(s.occupied().tolist()) == sorted(set(slots.tolist()))


def test_known_slots_skip_the_lookup():
    s = VoxelStore(0.1)
    keys = point_keys([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]], 0.1)
    first, _ = s.integrate(keys, np.zeros((2, 3), np.uint8), 0.0)
    again, _ = s.integrate(keys, np.full((2, 3), 9, np.uint8), 1.0, known=np.array([first[0], -1]))
    assert np.array_equal(again, first) and len(s) == 2 and s.color[first].tolist() == [[9] * 3] * 2


def test_store_grows_at_half_load_and_keeps_every_voxel():
    s = VoxelStore(1.0, capacity=16)
    keys = coords_to_keys(np.array([[i, -i, 2 * i] for i in range(40)]))
    s.integrate(keys[:8], np.zeros((8, 3), np.uint8), 0.0)
    assert s.capacity == 16 and s.epoch == 0
    s.heat[s.find(keys[:8])] = np.linspace(0.1, 0.8, 8, dtype=np.float32)
    slots, grown = s.integrate(keys, np.zeros((40, 3), np.uint8), 1.0)
    assert grown and s.capacity == 128 and len(s) == 40 and s.epoch == 1
    assert np.array_equal(s.find(keys), slots) and len(set(slots.tolist())) == 40
    assert np.allclose(s.heat[s.find(keys[:8])], np.linspace(0.1, 0.8, 8))  # heat travels with the voxel


def test_rebuild_keeps_only_the_chosen_voxels():
    s = VoxelStore(1.0, capacity=16)
    keys = coords_to_keys(np.array([[i, 0, 0] for i in range(6)]))
    slots, _ = s.integrate(keys, np.arange(18, dtype=np.uint8).reshape(6, 3), 3.0)
    s.heat[slots] = np.arange(6, dtype=np.float32) / 10
    s.rebuild(slots[[1, 4]])
    assert len(s) == 2 and s.epoch == 1
    found = s.find(keys)
    assert (found[[0, 2, 3, 5]] == -1).all() and (found[[1, 4]] >= 0).all()
    assert np.allclose(s.heat[found[[1, 4]]], [0.1, 0.4]) and s.color[found[4]].tolist() == [12, 13, 14]
    s.clear()
    assert len(s) == 0 and (s.find(keys) == -1).all()


def test_normals_average_per_voxel_and_zero_where_unknown():
    s = VoxelStore(1.0)
    slots, _ = s.integrate(coords_to_keys(np.array([[0, 0, 0], [3, 0, 0]])), np.zeros((2, 3), np.uint8), 0.0)
    s.add_normals(np.array([slots[0], slots[0]]), np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    n = s.normals(slots)
    assert np.allclose(n[0], [np.sqrt(0.5), np.sqrt(0.5), 0.0]) and np.array_equal(n[1], [0.0, 0.0, 0.0])


@PROPS
@given(st.lists(st.tuples(*[st.integers(-300, 300)] * 3), min_size=1, max_size=60), st.integers(4, 8))
def test_store_finds_every_inserted_key_and_no_other(cs, cap_bits):
    keys = coords_to_keys(np.array(cs))
    s = VoxelStore(0.1, capacity=1 << cap_bits)
    slots, _ = s.integrate(keys, np.zeros((len(keys), 3), np.uint8), 0.0)
    assert len(s) == len(np.unique(keys)) and 2 * len(s) <= s.capacity
    assert np.array_equal(s.find(keys), slots)
    absent = coords_to_keys(np.array([[1000, 1000, 1000], [-1000, 5, 5]]))
    assert s.find(absent).tolist() == [-1, -1]
    assert np.array_equal(keys_to_coords(s.keys[slots]), np.array(cs))


@pytest.mark.parametrize("vs", [0.02, 0.05])
def test_store_centres_are_the_key_centres(vs):
    s = VoxelStore(vs)
    p = np.array([[0.011, -0.37, 2.2], [-1.5, 0.0, 0.7]])
    slots, _ = s.integrate(point_keys(p, vs), np.zeros((2, 3), np.uint8), 0.0)
    assert np.allclose(s.centres[slots], keys_to_centres(point_keys(p, vs), vs), atol=1e-6)
    assert (np.abs(s.centres[slots] - p) <= vs / 2 + 1e-6).all()
