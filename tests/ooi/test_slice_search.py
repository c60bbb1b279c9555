"""Slice search: the best level and class win; bad ROIs give reasons, not crashes; the worker runs off-thread."""

from __future__ import annotations


import cv2
import numpy as np
import pytest

from hpt4m.config import OOIConfig
from hpt4m.errors import ConfigError
from hpt4m.ooi.classify import Classifier, make_classifier
from hpt4m.ooi.slice_search import SliceSearcher, crop_roi, slice_search
from hpt4m.types import ROI
from tests.helpers import make_roi

from .classifiers import GatedClassifier

H, W = 240, 320


def scene() -> np.ndarray:
    """Grey image, a red ball at (110, 120) and a green bottle standing at u 170..190 (20 px apart)."""
    img = np.full((H, W, 3), 150, dtype=np.uint8)
    cv2.circle(img, (110, 120), 22, (220, 20, 20), -1)
    cv2.rectangle(img, (170, 80), (190, 160), (20, 160, 30), -1)
    return img


def roi(box, level=100.0) -> ROI:
    return make_roi(box, level=level, n_voxels=10)


class Levels:
    """A cutter from fixed boxes per level (the map's part is tested in tests/thermal)."""

    def __init__(self, boxes: dict[float, tuple]) -> None:
        self.boxes = boxes

    def cut(self, level: float) -> list[ROI]:
        b = self.boxes.get(level)
        return [] if b is None else [roi(b, level)]


@pytest.fixture(scope="module")
def classic() -> Classifier:
    return make_classifier(OOIConfig(classifier="classic"))


def test_tighter_slice_isolates_the_ball(classic):
    # 100%: ball and bottle together; 60% and below: the ball alone
    boxes = {100.0: (70, 60, 210, 180), 80.0: (80, 70, 200, 170), 60.0: (84, 94, 136, 146), 40.0: (92, 102, 128, 138)}
    res = slice_search(Levels(boxes), scene(), classic, levels=(100, 80, 60, 40, 20))
    assert res.best_class == "red_ball" and res.best_level in (60.0, 40.0)
    assert res.best_score > 0.5
    by = {lv.level: lv for lv in res.levels}
    assert by[20.0].roi is None and by[20.0].reason == "no ROI" and by[20.0].scores == {}
    assert set(res.table()) == {100.0, 80.0, 60.0, 40.0}


def test_no_view_no_roi(classic):
    res = slice_search(None, scene(), classic)
    assert res.best_class is None and res.best_level is None and res.reason == "no ROI at any level"
    res = slice_search(Levels({}), scene(), classic)
    assert res.best_class is None and all(lv.reason == "no ROI" for lv in res.levels)


@pytest.mark.parametrize("box", [(W - 1, 10, W + 40, 50), (400, 300, 450, 350), (10, 10, 11, 11), (5, 5, 5, 5), (-50, -50, -10, -10)])
def test_degenerate_rois_are_skipped(classic, box):
    res = slice_search(Levels({100.0: box}), scene(), classic, levels=(100,))
    assert res.best_class is None
    assert "too small" in res.levels[0].reason


def test_roi_at_the_edge_is_clipped(classic):
    # a box hanging over the left edge still classifies its in-image part
    img = np.full((H, W, 3), 150, dtype=np.uint8)
    cv2.circle(img, (20, 120), 18, (220, 20, 20), -1)
    crop, mask, why = crop_roi(img, roi((-20, 95, 45, 145), 100.0))
    assert why == "" and crop.shape == (50, 45, 3) and mask.shape == (50, 45)
    res = slice_search(Levels({100.0: (-20, 95, 45, 145)}), img, classic, levels=(100,))
    assert res.best_class == "red_ball"


def test_empty_mask_is_skipped(classic):
    r = roi((10, 10, 60, 60), 100.0)
    r.mask[:] = False

    class One:
        def cut(self, level):
            return [r]

    res = slice_search(One(), scene(), classic, levels=(100,))
    assert res.best_class is None and "mask" in res.levels[0].reason


def test_bad_levels():
    with pytest.raises(ConfigError, match="percentages"):
        slice_search(None, scene(), make_classifier(OOIConfig()), levels=(0, 50))
    with pytest.raises(ConfigError, match="async or sync"):
        SliceSearcher(make_classifier(OOIConfig()), mode="later")


def test_async_never_blocks_and_serves_the_latest(classic):
    gated = GatedClassifier(classic)
    boxes = Levels({100.0: (84, 94, 136, 146)})
    with SliceSearcher(gated, levels=(100,), mode="async") as s:
        assert s.submit(boxes, scene(), 0, 0.0) is None
        assert gated.started.wait(10.0)  # the worker is inside the classifier with frame 0 and stays there
        for i in range(1, 10):  # nine more frames while it is busy: each submit returns (a blocking one would hang here)
            assert s.submit(boxes, scene(), i, i / 30) is None
        assert s.busy and gated.calls == 1
        assert s.dropped == 8  # frames 1..8 were replaced by the next before they started; 9 waits
        gated.gate.set()
        assert s.wait(10.0)
        latest = s.latest()
        assert latest is not None and latest.frame_index == 9 and latest.best_class == "red_ball"
        assert gated.calls == 2  # frame 0 and the latest, nothing in between
        done = s.poll()
        assert [r.frame_index for r in done] == [0, 9]
        assert s.poll() == []
    assert gated.threads == {"hpt4m-slice-search"}


def test_sync_runs_inline(classic):
    s = SliceSearcher(classic, levels=(100, 60), mode="sync")
    res = s.submit(Levels({100.0: (84, 94, 136, 146)}), scene(), 7, 0.2)
    assert res is not None and res.frame_index == 7 and res.best_class == "red_ball" and s.latest() is res
    s.close()


def test_forget_starts_a_new_run_whose_frames_count_from_zero(classic):
    with SliceSearcher(classic, levels=(100,), mode="sync") as s:
        s.submit(Levels({100.0: (84, 94, 136, 146)}), scene(), 676, 22.5)
        s.submit(Levels({100.0: (84, 94, 136, 146)}), scene(), 5, 0.2)  # an older frame: not the latest
        assert s.latest().frame_index == 676
        s.forget()  # the stage's reset: a loop or a seek back to the start
        assert s.latest() is None and s.poll() == []
        s.submit(Levels({100.0: (84, 94, 136, 146)}), scene(), 5, 0.2)
        assert s.latest().frame_index == 5


def test_async_survives_a_failing_classifier(classic):
    class Broken(Classifier):
        classes = classic.classes

        def _scores(self, crops):
            raise RuntimeError("model exploded")

    with SliceSearcher(Broken(), levels=(100,)) as s:
        s.submit(Levels({100.0: (84, 94, 136, 146)}), scene(), 1, 0.0)
        assert s.wait(5.0)
        assert s.latest() is None and "model exploded" in s.errors[-1]
        s.submit(Levels({}), scene(), 2, 0.1)  # the worker is still alive
        assert s.wait(5.0) and s.latest().frame_index == 2


def test_equal_crops_are_classified_once(classic):
    counting = GatedClassifier(classic)
    counting.gate.set()  # never held: this test only counts crops
    box = (84, 94, 136, 146)
    res = slice_search(Levels({100.0: (70, 60, 210, 180), 60.0: box, 40.0: box, 20.0: box}), scene(), counting,
                       levels=(100, 60, 40, 20))
    assert counting.n_crops == 2 and len(res.table()) == 4
    assert res.levels[1].scores == res.levels[3].scores and res.best_class == "red_ball"


def test_supporting_surface_leaves_the_crop(classic):
    # a hot ROI over the ball and the "table" under it: with the table as support the crop is the ball's
    img = scene()
    support = np.zeros((H, W), bool)
    support[150:, :] = True
    support[:, :60] = True
    crop, mask, why = crop_roi(img, roi((40, 90, 140, 220)), support=support)
    assert why == "" and crop.shape[:2] == (150 - 90 + 4, 140 - 60 + 4)  # the off-support part plus 4 px pad
    assert np.array_equal(crop, img[90:154, 56:140])
    assert np.array_equal(mask, ~support[90:154, 56:140])  # support pixels left the mask, the rest stayed
    _, _, why = crop_roi(img, roi((0, 160, 50, 230)), support=support)
    assert why == "ROI lies on supporting surfaces only"
    res = slice_search(Levels({100.0: (40, 90, 140, 220)}), img, classic, levels=(100,), support=support)
    assert res.best_class == "red_ball"


class ByWidth(Classifier):
    """A classifier that knows the answer: wide crops (the loose slices, ball and bottle) read as a confident
    red ball, narrow ones (the tight core, the bottle alone) as a less confident green bottle."""

    classes = ["background", "red_ball", "green_bottle"]

    def _scores(self, crops):
        return np.array([[0.0, 0.95, 0.05] if c.shape[1] > 60 else [0.1, 0.2, 0.7] for c in crops], dtype=np.float32)


def test_tightest_confident_level_wins_over_a_confident_neighbour_in_a_loose_slice():
    boxes = {100.0: (70, 60, 210, 180), 80.0: (80, 70, 200, 170), 40.0: (165, 75, 195, 165)}
    tight = slice_search(Levels(boxes), scene(), ByWidth(), levels=(100, 80, 40, 20))
    assert (tight.best_level, tight.best_class, tight.best_score) == (40.0, "green_bottle", pytest.approx(0.7))
    best = slice_search(Levels(boxes), scene(), ByWidth(), levels=(100, 80, 40, 20), select="best")
    assert best.best_class == "red_ball" and best.best_level in (100.0, 80.0)
    # the tight core unrecognised (below `confident`): the best score at any level
    low = slice_search(Levels(boxes), scene(), ByWidth(), levels=(100, 80, 40, 20), confident=0.8)
    assert low.best_class == "red_ball"
    with pytest.raises(ConfigError, match="tightest"):
        slice_search(Levels(boxes), scene(), ByWidth(), select="first")


def test_crop_context_grows_the_box_and_pads_the_mask_and_stops_at_the_image_edge():
    from hpt4m.types import ROI

    color = np.zeros((100, 200, 3), np.uint8)
    color[40:60, 90:130] = 255
    mask = np.zeros((20, 40), bool)
    mask[5:15, 10:30] = True
    roi = ROI((90, 40, 130, 60), mask, np.zeros(3), 1.0, 3, 20.0)
    crop, m, why = crop_roi(color, roi, context=0.25)  # 10 px more on every side
    assert why == "" and crop.shape == (40, 60, 3) and m.shape == (40, 60)
    assert m.sum() == mask.sum() and m[15:25, 20:40].all() and not m[:10].any()
    assert (crop[10:30, 10:50] == 255).all() and (crop[:10] == 0).all()
    edge = ROI((0, 0, 40, 20), np.ones((20, 40), bool), np.zeros(3), 1.0, 3, 20.0)
    crop, m, _ = crop_roi(color, edge, context=0.5)  # grows 20 px: clipped at the top-left corner
    assert crop.shape == (40, 60, 3) and m.shape == (40, 60) and m[:20, :40].all() and not m[20:].any()


def test_a_tight_slice_snaps_to_the_objects_it_covers_and_keeps_its_own_box():
    from types import SimpleNamespace

    from hpt4m.ooi.slice_search import snap_to_objects
    from hpt4m.types import ROI

    # the hot pixels cover the lower part of a tall object (its base) and graze a neighbour's corner
    hot = np.zeros((20, 30), bool)
    hot[:, :] = True
    roi = ROI((100, 80, 130, 100), hot, np.zeros(3), 1.0, 5, 20.0)
    tall = SimpleNamespace(box=(95, 20, 135, 100), mask=np.ones((80, 40), bool))  # 3200 px, 600 of them hot
    grazed = SimpleNamespace(box=(128, 90, 168, 130), mask=np.ones((40, 40), bool))  # 1600 px, 20 hot: < 10 %
    far = SimpleNamespace(box=(300, 300, 320, 320), mask=np.ones((20, 20), bool))
    box, mask = snap_to_objects(roi, [tall, grazed, far])
    assert box == (95, 20, 135, 100)  # the whole tall object; the grazed neighbour and the far one stay out
    assert mask.shape == (80, 40) and mask.all()
    flat = ROI((10, 10, 40, 30), np.ones((20, 30), bool), np.zeros(3), 1.0, 5, 20.0)
    assert snap_to_objects(flat, [tall, far]) is None  # a flat object in the removed table plane: no candidate
    partial = ROI((90, 60, 125, 110), np.ones((50, 35), bool), np.zeros(3), 1.0, 5, 20.0)
    box, mask = snap_to_objects(partial, [tall])  # the ROI sticks out beside and below the object: its box stays in
    assert box == (90, 20, 135, 110) and mask[40:, :35].all() and not mask[0, 0] and mask[0, 5]
