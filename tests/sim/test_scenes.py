"""Every shipped scene opens as a source and renders frames with ground truth; bad scene files fail clearly."""

import numpy as np
import pytest

from hpt4m.errors import SceneError
from hpt4m.sim import scene_names
from hpt4m.sources import open_source

# every shipped scene, read from the package's scenes folder: a new scene file is covered without editing this test
SCENES = scene_names()


def test_the_shipped_scenes_include_the_helmet_and_face_subjects():
    assert len(SCENES) >= 13 and SCENES == sorted(set(SCENES))
    assert {"two-balls", "yaw-sweep", "search-room", "clustered", "face-sweep", "face-poster"} <= set(SCENES)


@pytest.mark.parametrize("name", SCENES)
def test_scene_renders(name):
    """A few frames from the middle of the scene at 160 x 120: colour, finite depth mostly returned, ground truth."""
    with open_source(f"synthetic:{name}", width=160, height=120) as src:
        assert src.has_truth and src.seekable
        assert 20 * 30 <= src.frame_count <= 60 * 30
        src.seek(src.frame_count // 2)
        frames = [src.read() for _ in range(3)]
    assert [f.index for f in frames] == [src.frame_count // 2 + k for k in range(3)]
    assert frames[1].timestamp - frames[0].timestamp == pytest.approx(1 / src.fps)
    for f in frames:
        assert f.color.shape == (120, 160, 3) and f.color.dtype == np.uint8 and f.depth.dtype == np.float32
        assert np.isfinite(f.depth).all() and (f.depth > 0).mean() > 0.3
        assert f.truth is not None and f.truth.helmet_visible
        assert len(f.truth.objects) == len(src.scene.objects)


def test_scene_file_path_and_seek_determinism(tmp_path):
    from hpt4m.config import SCENES_DIR

    p = tmp_path / "s.yaml"
    p.write_text((SCENES_DIR / "two-balls.yaml").read_text())
    with open_source(str(p), width=160, height=120) as src:
        src.seek(100)
        a = src.read()
        src.seek(100)
        b = src.read()
    assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)


@pytest.mark.parametrize(
    "text, words",
    [
        ("camera: {fovv: 3}\n", ["camera.fovv", "unknown key"]),
        ("trajectory: {kind: look_targets, targets: [nope]}\n", ["trajectory.targets[0]", "nope"]),
        ("objects: [{name: a, cls: teapot}]\n", ["objects[0].cls", "teapot"]),
        ("camera: {position: [1, 2]}\n", ["camera.position", "3 numbers"]),
        ("camera: {path: [{t: 2, position: [0, 0, 1]}, {t: 1, position: [1, 0, 1]}]}\n",
         ["camera.path[1].t", "not after the previous waypoint"]),
        ("camera: {path: [{t: 0, position: [0, 0]}]}\n", ["camera.path[0].position", "3 numbers"]),
    ],
)
def test_bad_scene_names_file_and_key(tmp_path, text, words):
    p = tmp_path / "bad.yaml"
    p.write_text("subject: {}\n" + text)
    with pytest.raises(SceneError) as e:
        open_source(str(p))
    for w in [str(p)] + words:
        assert w in str(e.value)


def test_unknown_scene_lists_shipped():
    with pytest.raises(SceneError, match="yaw-sweep"):
        open_source("synthetic:no-such-scene")
