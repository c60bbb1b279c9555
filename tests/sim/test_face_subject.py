"""The helmet-free subject (subject.head: face): scenes render with sane truth, the geometry and the face
texture land where the truth says, the texture bake is exact on a known warp, and (where the MediaPipe
models are installed) the landmark model finds the rendered face with its landmarks on it."""

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from hpt4m.config import STATIC_DIR
from hpt4m.errors import SceneError
from hpt4m.geometry import project_points, transform_points
from hpt4m.sim import Simulator, face_landmarks_head, load_scene, scene_names
from hpt4m.sim.face_bake import bake_texture, fade_sides
from hpt4m.sim.face_head import canonical_face_mesh, face_texture
from hpt4m.sim.render import mip_pyramid, sample_bilinear
from hpt4m.sources import open_source

from tests.helpers import NO_NOISE, REAL

# every shipped scene whose subject has the bare face head (a new face scene is covered without editing this test)
FACE_SCENES = [n for n in scene_names() if load_scene(n).subject.head == "face"]


def frontal(overrides=None):
    """face-sweep at 640x480 without sensor noise and wobble, at t = 0 (facing the camera, 1.1 m away)."""
    s = Simulator(load_scene("face-sweep", overrides={"sensor": NO_NOISE, "trajectory": {"wobble_deg": 0.0}, **(overrides or {})}))
    return s, s.frame(0)


def front_facing_landmarks(min_nz=0.6):
    """Ids of landmarks away from the mesh's outer rim whose surface faces straight out of the face."""
    m = canonical_face_mesh()
    v = m.vertices[m.triangles]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    vn = np.zeros((468, 3))
    np.add.at(vn, m.triangles.ravel(), np.repeat(n, 3, axis=0))
    vn /= np.linalg.norm(vn, axis=1, keepdims=True)
    return np.flatnonzero(vn[:, 2] > min_nz)


def test_the_five_face_scenes_ship():
    assert {"face-sweep", "face-turn-360", "face-search-room", "face-search-room-facing", "face-poster"} <= set(FACE_SCENES)


@pytest.mark.parametrize("name", FACE_SCENES)
def test_face_scene_renders_with_sane_truth(name):
    with open_source(f"synthetic:{name}", width=160, height=120) as src:
        assert src.scene.subject.head == "face" and src.has_truth
        assert 20 * 30 <= src.frame_count <= 60 * 30
        for i in (src.frame_count // 6, src.frame_count // 3, src.frame_count // 2):  # face-search-room: in view
            src.seek(i)
            f = src.read()
            assert f.color.shape == (120, 160, 3) and (f.depth > 0).mean() > 0.3
            T = f.truth.T_camera_head
            assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(T[:3, :3]), 1.0)
            assert 1.0 < T[2, 3] < 5.5  # the head is in front of the camera, in the room
            assert f.truth.helmet_visible  # the head (here bare) covers pixels
            assert len(f.truth.objects) == len(src.scene.objects)


def test_face_sweep_covers_yaw_75_and_pitch_30():
    s = Simulator(load_scene("face-sweep"), width=64, height=48)
    base = np.radians(s.scene.trajectory.yaw_deg)
    st = [s.trajectory.state(t) for t in np.arange(0, s.scene.trajectory.duration, 1 / 30)]
    yaw = np.degrees(np.angle(np.exp(1j * (np.array([x.yaw for x in st]) - base))))
    pitch = np.degrees([x.pitch for x in st])
    assert 74 < yaw.max() < 77 and -77 < yaw.min() < -74
    assert 29 < pitch.max() < 32 and -32 < pitch.min() < -29


def test_face_turn_360_comes_all_the_way_round():
    s = Simulator(load_scene("face-turn-360"), width=64, height=48)
    yaw = np.unwrap([s.trajectory.state(t).yaw for t in np.arange(0, s.scene.trajectory.duration, 1 / 30)])
    assert np.degrees(yaw[-1] - yaw[0]) > 3 * 350


def _facing_deg(state, camera_centre):
    """Angle between the head's forward axis and its line of sight to the camera (0: facing it squarely)."""
    to_cam = camera_centre - state.position
    return float(np.degrees(np.arccos(state.T_world_head[:3, 0] @ to_cam / np.linalg.norm(to_cam))))


def test_face_search_room_facing_shows_the_face_during_the_dwells():
    """The facing twin of face-search-room: on every dwell the subject's face is within 60 deg of the camera and
    1.5-4 m from it, each bottle looked at is in the subject's sight, the hidden bottle never is, and the camera
    sees all four bottles. face-search-room itself sees the face on no dwell (its camera is behind the subject)."""
    from hpt4m.sim.truth import visible_all

    s = Simulator(load_scene("face-search-room-facing"), width=160, height=120)
    c = s.T_world_camera[:3, 3]
    names = s.world.object_names
    dwells: dict[str, list[float]] = {}
    for t in np.arange(0, s.scene.trajectory.duration, 0.2):
        st = s.trajectory.state(t)
        seen = visible_all(s.world, st.position)
        assert not seen[names.index("bottle_hidden")], f"the subject sees the hidden bottle at t = {t:.1f} s"
        assert 1.5 < np.linalg.norm(c - st.position) < 4.0
        if st.looking_at:
            assert seen[names.index(st.looking_at)]
            dwells.setdefault(st.looking_at, []).append(_facing_deg(st, c))
    assert set(dwells) == {"bottle_1", "bottle_2", "bottle_3"}
    assert max(max(v) for v in dwells.values()) < 60.0
    f = s.frame(s.frame_count // 2)
    assert all(o.visible_from_camera for o in f.truth.objects)  # the hidden bottle too: the agent can flag it
    assert f.truth.helmet_visible  # the head is in the image
    back = Simulator(load_scene("face-search-room"), width=64, height=48)
    c0 = back.T_world_camera[:3, 3]
    behind = [_facing_deg(st, c0) for st in (back.trajectory.state(t) for t in np.arange(0, 40, 0.2)) if st.looking_at]
    assert min(behind) > 90.0


def test_rendered_depth_agrees_with_the_landmarks_truth():
    s, f = frontal()
    ids = front_facing_landmarks()
    P = transform_points(f.truth.T_camera_head, face_landmarks_head(s.scene.subject.face.scale)[ids])
    uv, z = project_points(P, f.intrinsics)
    d = f.depth[np.round(uv[:, 1]).astype(int), np.round(uv[:, 0]).astype(int)]
    err = np.abs(d - z)
    assert len(ids) > 150 and np.median(err) < 0.003 and np.percentile(err, 90) < 0.01
    # the scene's face is not the canonical one: unscaled landmarks miss the surface
    uv1, z1 = project_points(transform_points(f.truth.T_camera_head, face_landmarks_head()[ids]), f.intrinsics)
    d1 = f.depth[np.round(uv1[:, 1]).astype(int), np.round(uv1[:, 0]).astype(int)]
    assert np.median(np.abs(d1 - z1)) > 2 * np.median(err)


def test_face_texture_lands_on_the_face():
    """Lit by ambient light alone, a pixel shows its texel: at every front-facing landmark the render
    matches the texture at the landmark's UV (at the mip level the renderer picks), and not the texture
    3 % further down the face."""
    s, f = frontal(overrides={"ambient": 1.0, "lights": []})
    m = canonical_face_mesh()
    ids = front_facing_landmarks()
    uv, _ = project_points(transform_points(f.truth.T_camera_head, face_landmarks_head(s.scene.subject.face.scale)[ids]), f.intrinsics)
    seen = f.color[np.round(uv[:, 1]).astype(int), np.round(uv[:, 0]).astype(int)].astype(np.float64)
    tex = mip_pyramid(face_texture(s.scene.subject.face.texture).image)[2]  # 128 texels: about one per pixel at 1.1 m
    baked = sample_bilinear(tex, m.uv[ids]) * 255
    moved = sample_bilinear(tex, m.uv[ids] + [0.0, 0.03]) * 255
    assert np.median(np.abs(seen - baked)) < 5 and np.median(np.abs(seen - moved)) > 12
    assert np.corrcoef(seen.mean(1), baked.mean(1))[0, 1] > 0.8


def test_face_features_are_where_the_landmarks_are():
    """Under the scene's lights: eyebrows and eyes are darker than forehead and cheeks."""
    s, f = frontal()
    ids = [151, 50, 280, 52, 282, 159, 386]  # forehead, cheeks, lower eyebrows, upper lids
    uv, _ = project_points(transform_points(f.truth.T_camera_head, face_landmarks_head(s.scene.subject.face.scale)[ids]), f.intrinsics)
    c = f.color[np.round(uv[:, 1]).astype(int), np.round(uv[:, 0]).astype(int)].astype(np.float64)
    skin, brows, lids = c[:3].mean(1).mean(), c[3:5].mean(1).mean(), c[5:7].mean(1).mean()
    assert brows < 0.7 * skin and lids < 0.8 * skin


def test_bake_is_exact_on_a_known_warp():
    """A 'photo' that is a texture already, with landmarks at the UV positions: the bake gives it back."""
    rng = np.random.default_rng(0)
    size = 256
    small = rng.integers(0, 255, (16, 16, 3)).astype(np.uint8)
    photo = np.kron(small, np.ones((16, 16, 1), np.uint8))  # blocks: bilinear resampling is exact inside
    pts = canonical_face_mesh().uv * size
    tex, covered = bake_texture(photo, pts, size)
    inner = covered & (np.abs(np.diff(photo.astype(int), axis=0, prepend=0)).sum(2) == 0)
    assert covered.mean() > 0.4
    assert np.abs(tex[inner].astype(int) - photo[inner]).max() <= 1
    faded = fade_sides(tex, (200, 150, 120), size)
    assert np.abs(faded[0, 0].astype(int) - (200, 150, 120)).max() <= 1  # outside the face: plain skin


def test_helmet_is_still_the_default_head():
    assert load_scene("yaw-sweep").subject.head == "helmet"
    assert len(Simulator(load_scene("yaw-sweep"), width=32, height=24).world.head.color) > 10  # helmet + balls


@pytest.mark.parametrize(
    "subject, words",
    [
        ("{head: face, face: {texture: nobody}}", ["subject.face.texture", "nobody", "obama"]),
        ("{head: hat}", ["subject.head", "hat"]),
        ("{head: face, face: {hair_color: [1, 2]}}", ["subject.face.hair_color", "3 numbers"]),
    ],
)
def test_bad_face_subject_names_the_key(tmp_path, subject, words):
    p = tmp_path / "bad.yaml"
    p.write_text(f"subject: {subject}\n")
    with pytest.raises(SceneError) as e:
        load_scene(p)
    for w in [str(p)] + words:
        assert w in str(e.value)


def _models_dir() -> Path:
    """HPT4M_FACE_MODELS when it holds the MediaPipe models, else the shipped ones (static/models/face, package data)."""
    d = os.environ.get("HPT4M_FACE_MODELS")
    if d and (Path(d) / "face_landmark.tflite").is_file() and (Path(d) / "face_detection_full_range_sparse.tflite").is_file():
        return Path(d)
    return STATIC_DIR / "models" / "face"


@pytest.mark.parametrize("frame", [0, 16, 44])  # yaw 0, about -45 and -70 deg from frontal
def test_landmark_model_finds_the_rendered_face(frame):
    from hpt4m.sim.face_bake import FaceLandmarker, find_face

    s = Simulator(load_scene("face-sweep"))
    f = s.frame(frame)
    lm = find_face(FaceLandmarker(_models_dir(), full_range=True), f.color)
    assert lm is not None
    truth, _ = project_points(transform_points(f.truth.T_camera_head, face_landmarks_head(s.scene.subject.face.scale)), f.intrinsics)
    err = np.linalg.norm(lm.points[:, :2] - truth, axis=1)
    face_px = truth[:, 1].max() - truth[:, 1].min()
    assert np.median(err) < 0.08 * face_px  # on the face, within a few pixels of where they truly are


def test_poster_is_a_face_on_a_plane():
    """face-poster: the picture shows its texture (not a plain colour) and its depth is the wall plane."""
    s = Simulator(load_scene("face-poster", overrides={"sensor": NO_NOISE}))
    f = s.frame(0)
    p = s.scene.posters[0]
    c = np.asarray(p.position, dtype=np.float64)
    half = 0.4 * p.size[0] / 2  # the middle 40 % of the picture
    corners = c + np.array([[0, -half, -half], [0, half, half]])
    uv, _ = project_points(transform_points(np.linalg.inv(f.truth.T_world_camera), corners), f.intrinsics)
    u0, u1 = sorted(uv[:, 0].astype(int))
    v0, v1 = sorted(uv[:, 1].astype(int))
    patch, depth = f.color[v0:v1, u0:u1].astype(float), f.depth[v0:v1, u0:u1]
    assert patch.size > 300 and patch.mean(2).std() > 10  # a face: dark eyes and brows on skin
    vv, uu = np.mgrid[v0:v1, u0:u1]
    rays = np.stack([(uu - f.intrinsics.cx) / f.intrinsics.fx, (vv - f.intrinsics.cy) / f.intrinsics.fy, np.ones_like(depth)], -1)
    world = transform_points(f.truth.T_world_camera, (rays * depth[..., None]).reshape(-1, 3))
    assert np.abs(world[:, 0] - c[0]).max() < 0.003  # flat, on the wall


def test_bad_poster_names_the_key(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("posters: [{name: p, image: nobody}]\n")
    with pytest.raises(SceneError, match=r"posters\[0\]\.image.*nobody"):
        load_scene(p)


PHOTO = REAL / "faces" / "obama.jpg"


@pytest.mark.skipif(not PHOTO.is_file(), reason="needs ../shared/data/real/faces")
def test_bake_rebuilds_the_shipped_texture(tmp_path):
    """The one-time build step, run again on the source photo, gives the committed texture and card."""
    from hpt4m.sim.face_bake import main

    out = tmp_path / "obama.png"
    assert main([str(PHOTO), "--models", str(_models_dir()), "--out", str(out)]) == 0
    shipped = cv2.imread(str(STATIC_DIR / "sim" / "face" / "obama.png")).astype(int)
    assert np.abs(cv2.imread(str(out)).astype(int) - shipped).mean() < 1.0
    card = json.loads(out.with_suffix(".json").read_text())
    assert len(card["landmarks_px"]) == 468 and card["landmark_presence"] > 0.9
    shipped_card = json.loads((STATIC_DIR / "sim" / "face" / "obama.json").read_text())
    assert np.abs(np.array(card["landmarks_px"]) - shipped_card["landmarks_px"]).max() < 0.5
    assert card["skin_rgb"] == list(face_texture("obama").skin_rgb)
