"""Several people in the thermal map (issue 24): a layer per person on the same voxels, the team's heat the highest
of the layers, everyone's body out of the map."""

from __future__ import annotations

import numpy as np
import pytest

from hpt4m.config import Config
from hpt4m.thermal import ThermalMap
from hpt4m.thermal.map import PersonHead
from tests.helpers import synthetic_frames


@pytest.fixture(scope="module")
def search_frames():
    # search-room from 3 s: the subject turns to bottle_1 and dwells (frames every 1/30 s, 160 x 120 to be quick)
    return synthetic_frames("search-room", start=90, n=45, width=160, height=120)


def _maps(subject_mask: str = "silhouette"):
    cfg = Config()
    cfg.thermal.subject_mask = subject_mask
    return ThermalMap(cfg.thermal, cfg.camera), ThermalMap(cfg.thermal, cfg.camera)


def test_one_person_as_a_layer_is_the_one_person_map(search_frames):
    """The layered path with one person gives the map, frame by frame, exactly what the one-person path gives."""
    solo, layered = _maps()
    for frame in search_frames:
        T = frame.truth.T_camera_head
        a = solo.update(frame, T)
        b = layered.update(frame, T, people=[PersonHead(4, T)])
        assert np.array_equal(a.point_heat, b.point_heat) and a.n_heated == b.n_heated
        assert a.motion_factor == b.motion_factor and a.head_speed_deg == b.head_speed_deg
    ca, ha, _ = solo.voxels()
    cb, hb, _ = layered.voxels()
    assert len(ha) > 50 and np.array_equal(ha, hb) and np.array_equal(ca, cb)
    lc, lh = layered.layer_voxels(4)
    assert np.array_equal(np.sort(lh), np.sort(hb)) and layered.people == [4] and solo.people == []
    assert layered.rois_at() and [r.total_heat for r in solo.rois_at()] == [r.total_heat for r in layered.rois_at()]


def test_two_people_heat_their_own_layers_and_the_team_map_is_the_highest(search_frames):
    """Person 1 the scene's subject; person 2 a head at the camera looking the other way (at the room's left
    wall): each heats their own voxels, the team's heat is the per-voxel maximum, and a person not in the list
    any more only cools."""
    _, m = _maps()
    T_other = np.eye(4)
    T_other[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # head +x = camera -z: behind the camera
    T_other[:3, 3] = (0.0, 0.0, 0.3)
    for frame in search_frames:
        T = frame.truth.T_camera_head
        m.update(frame, T, people=[PersonHead(1, T), PersonHead(2, T_other, 0.9)])
    c1, h1 = m.layer_voxels(1)
    c2, h2 = m.layer_voxels(2)
    assert len(h1) > 50 and len(h2) == 0  # nothing the camera sees lies behind it: person 2 heated nothing
    st = m.store
    warm = np.flatnonzero(st.heat > 0)
    assert np.array_equal(st.heat[warm], np.maximum(st.layers[1][warm], st.layers[2][warm]))
    before = float(h1.sum())
    frame = search_frames[-1]
    m.update(frame, None, people=[PersonHead(2, None)], t=frame.timestamp + 0.1)  # person 1 gone: cools
    assert 0 < float(m.layer_voxels(1)[1].sum()) < before


def test_another_person_s_body_gets_no_heat(search_frames):
    """The subject dwells on bottle_1. Alone, the bottle heats; with a second person standing at the bottle (head
    0.35 m above it), the bottle is that person's body: out of the map, no heat in anyone's layer. (The column
    mask: a head floating over a bottle has no body for the silhouette to grow down; the simulator's people do.)"""
    alone, two = _maps("column")
    cfg = Config()
    for frame in search_frames:
        T = frame.truth.T_camera_head
        bottle = next(o for o in frame.truth.objects if o.name == "bottle_1")
        up = frame.truth.T_world_camera[2, :3]  # world +z in the camera frame
        T2 = np.eye(4)
        T2[:3, 3] = bottle.position_camera + 0.35 * up
        alone.update(frame, T)
        upd = two.update(frame, T, people=[PersonHead(0, T), PersonHead(1, T2)])
    T_wc = search_frames[-1].truth.T_world_camera
    b_world = T_wc[:3, :3] @ bottle.position_camera + T_wc[:3, 3]

    def heat_near_bottle(pts, heat):  # on the bottle: within its box, grown by a voxel
        near = np.all(np.abs(pts - b_world) < bottle.size / 2 + cfg.thermal.voxel_size, axis=1)
        return float(heat[near].sum())

    pts, heat, _ = alone.voxels()
    assert heat_near_bottle(pts, heat) > 0.5  # the control: alone, the dwell heats the bottle
    for pid in (0, 1):
        assert heat_near_bottle(*two.layer_voxels(pid)) == 0.0, pid
    pts, heat, _ = two.voxels()
    assert heat_near_bottle(pts, heat) == 0.0 and upd.n_body > 0


def test_each_person_has_their_own_rois_and_the_layers_are_the_team_map_s_rows(search_frames):
    """Person 1 dwells on bottle_1 (the scene's subject), person 2 heats nothing: person 1's ROIs are the team's
    (the same heat), person 2 has none, an unknown person has no slice view; voxel_layers gives each voxel's
    heat per layer in voxels()'s rows, the team's heat their maximum."""
    _, m = _maps()
    T_other = np.eye(4)
    T_other[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]  # looks away from everything in view
    for frame in search_frames:
        T = frame.truth.T_camera_head
        m.update(frame, T, people=[PersonHead(1, T), PersonHead(2, T_other)])
    team, own = m.rois_at(), m.rois_at(person=1)
    assert team and [r.total_heat for r in own] == [r.total_heat for r in team]
    assert [r.box for r in own] == [r.box for r in team] and own[0].attention > 0  # heated now: attended
    assert m.rois_at(person=2) == [] and m.slice_view(person=7) is None
    ids, layers = m.voxel_layers()
    _, heat, _ = m.voxels()
    assert ids == [1, 2] and layers.shape == (len(heat), 2)
    assert np.array_equal(layers.max(axis=1), heat) and not layers[:, 1].any()
    solo, _ = _maps()
    solo.update(search_frames[0], search_frames[0].truth.T_camera_head)
    assert solo.voxel_layers() == ([], None)


def test_person_rois_are_cut_when_read_from_the_frame_they_were_taken_in(search_frames):
    """CutOnRead (FrameResult.person_rois): each person's ROIs, cut from their slice view of that frame when first
    read. Read after the map moved on, they are still that frame's (the view is a snapshot); a person with a layer
    but no hot voxels reads []; one with no layer is a KeyError, as in a dict."""
    from hpt4m.thermal.slicing import CutOnRead

    m, _ = _maps()
    for frame in search_frames[:42]:  # ROIs appear from about frame 34 at this size
        m.update(frame, frame.truth.T_camera_head, people=[PersonHead(0, frame.truth.T_camera_head), PersonHead(5, None)])
    level = m.cfg.slice_percent
    now = m.rois_at(level, 0)
    lazy = CutOnRead({pid: m.slice_view(pid) for pid in m.people}, level)
    for frame in search_frames[42:]:  # the map moves on (and the bottle heats) before anyone reads them
        m.update(frame, frame.truth.T_camera_head, people=[PersonHead(0, frame.truth.T_camera_head)])
    assert sorted(lazy) == [0, 5] and len(lazy) == 2
    heat = [r.total_heat for r in lazy[0]]
    assert now and heat == [r.total_heat for r in now] != [r.total_heat for r in m.rois_at(level, 0)]
    assert lazy[0] is lazy[0] and lazy[5] == []
    with pytest.raises(KeyError):
        lazy[7]
