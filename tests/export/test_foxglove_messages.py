"""The one FrameResult -> Foxglove messages mapping (hpt4m.export.foxglove_messages) that process --mcap and the live
bridge share: OOI boxes by state, replaced by id and deleted when gone, the alert's undiscovered highlighted until
cleared, the alert logged at WARNING, rates that start again when time goes back. Messages are encoded by
foxglove-sdk and decoded with the schema it ships for them."""

from __future__ import annotations

import pytest

from hpt4m.config import load_config
from hpt4m.engine import Engine
from hpt4m.export.foxglove_messages import ALERT_RGB, FoxgloveMessages, OoiBox
from hpt4m.ooi.events import Alert, InstanceInfo
from hpt4m.ooi.instance_map import STATE_COLORS
from hpt4m.sources import open_source


@pytest.fixture(scope="module")
def result():
    engine = Engine(load_config(overrides={"thermal": {"pose": "truth"}}))
    try:
        with open_source("synthetic:two-balls", width=160, height=120) as src:
            for i, f in enumerate(src):
                r = engine.step(f)
                if i == 2:
                    return r
    finally:
        engine.close()


def decode(msg):
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    schema = type(msg).get_schema()
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name)).FromString(msg.encode())


def rgb(entity):
    c = entity.cubes[0].color
    return tuple(round(v * 255) for v in (c.r, c.g, c.b))


def at(m, result, t, **kw):
    """m.messages(result, ...) with the frame at source time t (s): the rates go by the frame's time."""
    t0, result.frame.timestamp = result.frame.timestamp, t
    try:
        return dict(m.messages(result, **kw))
    finally:
        result.frame.timestamp = t0


BOXES = [OoiBox(1, "green_bottle #1", "discovered", (1.0, 0.0, 0.5)), OoiBox(2, "green_bottle #2", "undiscovered", (2.0, 0.0, 0.5))]


def test_ooi_boxes_by_state_then_the_alerts_undiscovered_highlighted_until_cleared(result):
    m = FoxgloveMessages(box_size=0.3)
    out = at(m, result, 1.0, instances=BOXES, events=[])
    ents = {e.id: e for e in decode(out["/ooi"]).entities}
    assert rgb(ents["ooi-1"]) == STATE_COLORS["discovered"] and rgb(ents["ooi-2"]) == STATE_COLORS["undiscovered"]
    assert ents["ooi-2"].texts[0].text == "green_bottle #2 (undiscovered)"
    assert ents["ooi-1"].cubes[0].size.x == pytest.approx(0.3)

    alert = Alert(t=1.0, frame=3, lost_s=3.0, cls="green_bottle",
                  undiscovered=(InstanceInfo(2, "green_bottle", [2.0, 0.0, 0.5], "1/2", number=2),))
    out = at(m, result, 2.0, instances=BOXES, events=[alert])
    ents = {e.id: e for e in decode(out["/ooi"]).entities}
    assert rgb(ents["ooi-2"]) == ALERT_RGB and ents["ooi-2"].texts[0].text == "LEFT UNDISCOVERED: green_bottle #2"
    assert rgb(ents["ooi-1"]) == STATE_COLORS["discovered"]
    log = decode(out["/events"])
    assert log.level == 3 and log.name == "subject_lost" and '"alert": true' in log.message  # 3: WARNING

    m.clear_alert()  # acknowledged
    out = at(m, result, 3.0, instances=BOXES, events=[])
    ents = {e.id: e for e in decode(out["/ooi"]).entities}
    assert rgb(ents["ooi-2"]) == STATE_COLORS["undiscovered"] and "/events" not in out

    out = at(m, result, 4.0, instances=BOXES[:1], events=[])  # instance 2 is gone (a reset map)
    update = decode(out["/ooi"])
    assert [e.id for e in update.entities] == ["ooi-1"] and [d.id for d in update.deletions] == ["ooi-2"]


def test_rates_follow_source_time_and_start_again_when_it_goes_back(result):
    m = FoxgloveMessages(box_size=0.3, cloud_hz=2.0, thermal_hz=2.0, scene_hz=5.0)
    topics = [set(at(m, result, t, instances=BOXES, events=[])) for t in (5.0, 5.1, 5.6, 0.2)]  # 0.2: a loop
    assert [("/thermal" in s, "/cloud" in s, "/ooi" in s) for s in topics] == [
        (True, True, True), (False, False, False), (True, True, True), (True, True, True)]
    assert all({"/camera/image", "/camera/calibration", "/tf"} <= s for s in topics)


def test_only_wanted_topics_are_built(result):
    m = FoxgloveMessages(box_size=0.3)
    out = m.messages(result, instances=BOXES, wanted=lambda topic: topic == "/tf")
    assert [k for k, _ in out] == ["/tf"]


def _cells(grid):
    import numpy as np

    g = decode(grid)
    cells = np.frombuffer(g.data, dtype=[("rgba", "u1", 4), ("heat", "<f4")]).reshape(-1, g.row_count, g.column_count)
    return g, cells


def test_a_wide_warm_box_gets_coarser_cells_holding_the_hottest_voxel(result):
    """Warm voxels 6 m apart span a box of 1.36 M voxels of 0.03 m; past MAX_GRID_CELLS the cells are k voxels wide,
    each holding the hottest voxel in it, where that voxel is."""
    import dataclasses

    import numpy as np

    from hpt4m.export import foxglove_messages as fm

    vs = 0.03
    near = (np.array([[0.0, 0.0, 0.0], [0.03, 0.0, 0.0], [0.3, 0.15, 0.09]]) + 0.004).astype(np.float32)
    far = np.array([[6.0, 3.0, 2.0]], np.float32) + 0.004
    r = dataclasses.replace(result, voxel_centres=np.vstack([near, far]),
                            voxel_heat=np.array([0.2, 0.9, 0.5, 0.7], np.float32),
                            voxel_colors=np.array([[1, 1, 1], [9, 9, 9], [5, 5, 5], [7, 7, 7]], np.uint8))
    m = FoxgloveMessages(box_size=0.3)
    dense = int(np.prod(np.floor(np.vstack([near, far]).max(0) / vs) - np.floor(near.min(0) / vs) + 1))
    assert dense > fm.MAX_GRID_CELLS  # 201 x 101 x 67 voxels, 1.36 M
    g, cells = _cells(m.voxel_grid(r, m.timestamp(0), vs))
    k = round(g.cell_size.x / vs)
    assert k > 1 and g.column_count * g.row_count * cells.shape[0] <= fm.MAX_GRID_CELLS
    warm = cells["heat"][cells["rgba"][..., 3] > 0]
    # k == 2: the first two voxels (side by side) share one coarse cell, and the hotter one's heat is its
    assert k == 2 and sorted(warm.tolist()) == pytest.approx([0.5, 0.7, 0.9])
    kk, jj, ii = np.nonzero(cells["rgba"][..., 3])
    origin = np.array([g.pose.position.x, g.pose.position.y, g.pose.position.z])
    corners = origin + np.stack([ii, jj, kk], 1) * g.cell_size.x
    for p in (near[1], far[0]):  # each voxel lies in the coarse cell that holds its heat
        assert any(((c <= p) & (p < c + g.cell_size.x)).all() for c in corners)
    small = dataclasses.replace(r, voxel_centres=near, voxel_heat=r.voxel_heat[:3], voxel_colors=r.voxel_colors[:3])
    g, cells = _cells(m.voxel_grid(small, m.timestamp(0), vs))
    assert g.cell_size.x == pytest.approx(vs)  # a small box keeps the map's own cells
