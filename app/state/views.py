"""What the workbench draws of one frame (View), built from the engine's FrameResult by view_from_result.

Map things (voxels, ROIs, OOI instances, frontiers) are in the map's world frame, as the engine gives them;
camera-frame things (cloud, head pose, gaze) hang under T_world_camera."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from numpy.typing import NDArray

from hpt4m.geometry import invert_T, project, unproject_pixels, world_camera_pose
from hpt4m.ooi.events import instance_name
from hpt4m.types import Intrinsics

from hpt4m.thermal.sampling import effective_stride
from hpt4m.thermal.slicing import slice_threshold

from .coloring import heat_image, person_color
from .decimation import gaze_length
from .events import event_line

if TYPE_CHECKING:
    from hpt4m.types import ROI, Frame, FrameResult, OOIResult

# Camera pose used for display when neither the source nor the config gives one: camera 1.2 m above the
# floor, looking along world +y, so the OpenCV frame (x right, y down, z forward) shows upright in a z-up view.
DEFAULT_T_WORLD_CAMERA = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.2], [0.0, 0.0, 0.0, 1.0]]
)


INSTANCE_BOX = 0.25
"""Side of the cube drawn round an OOI instance (the OOI map keeps a position, not an extent), metres."""


@dataclass
class InstanceView:
    """One OOI instance as drawn: a box with a label coloured by state."""

    id: int
    cls: str
    state: str  # "current" | "discovered" | "undiscovered"
    score: float  # 0..1, mean classifier score of its class
    center_world: NDArray[np.float64]  # (3,) map world frame, metres
    size: NDArray[np.float64]  # (3,) extent, metres
    box_px: Optional[tuple[int, int, int, int]] = None  # (u0, v0, u1, v1) in the colour frame, if in view
    number: int = 0  # 1..n among its class (Instance.number); 0 = none, the id is shown

    @property
    def name(self) -> str:
        """"green_bottle #2": how every output names it (hpt4m.ooi.events.instance_name)."""
        return instance_name(self.cls, self.number or self.id)

    @property
    def label(self) -> str:
        return f"{self.name} · {self.state}"  # the colour says the state too; the score is in the panel


@dataclass
class PersonView:
    """A tracked person other than the primary one (whose pose is View.pose): head and gaze in their colour."""

    id: int
    T_camera_head: NDArray[np.float64]  # (4, 4)
    gaze_length: float  # m, to the first surface the gaze meets
    color: tuple[int, int, int]
    source: str  # "face" | "depth"


@dataclass
class RoiView:
    """One hot ROI cluster: its box in 3D and in the image, its crop."""

    center_world: NDArray[np.float64]  # (3,) heat-weighted centre, map world frame
    size: NDArray[np.float64]  # (3,) extent, metres (the pixel box at the centre's depth)
    box_px: tuple[int, int, int, int]  # (u0, v0, u1, v1)
    crop: NDArray[np.uint8]  # (h, w, 3) RGB


@dataclass
class View:
    """Everything the workbench draws for one frame, built by view_from_result.

    One display frame: the map's world frame (the engine's T_world_camera maps camera points into it).
    Camera-frame things (cloud, head pose, gaze) hang under T_world_camera; world things (voxels, ROIs, OOIs,
    frontiers) are given in the world frame. T_display_world puts that world upright (z up) in the viewer.
    """

    frame: Any  # hpt4m.types.Frame
    T_world_camera: NDArray[np.float64]  # (4, 4) camera frame -> map world
    T_display_world: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.eye(4))  # map world -> viewer (z up)
    pose: Any = None  # HeadPose (camera frame) or None
    reason: str = ""  # why there is no pose
    track: Any = None  # the engine's TrackResult (its detail describes and draws itself), None without a result
    envelope_diameter: float = 0.0  # m, the gaze envelope the engine used for this frame (0: no result)
    envelope_range: float = 0.0  # m, its length from the head
    gaze_length: float = 0.0  # m, where the gaze meets the first surface (<= envelope_range)
    true_T_camera_head: Optional[NDArray[np.float64]] = None
    pixel_heat: Optional[NDArray[np.float32]] = None  # (H, W) heat of each pixel's point in [0, 1], None = no map
    map_points: Optional[NDArray[np.float32]] = None  # (M, 3) warm voxel centres, map world frame
    map_heat: Optional[NDArray[np.float32]] = None  # (M,)
    map_colors: Optional[NDArray[np.uint8]] = None  # (M, 3) their palette colours
    map_layers: Optional[NDArray[np.float32]] = None  # (M, P) several people: each voxel's heat in each one's layer
    layer_ids: list[int] = dataclasses.field(default_factory=list)  # the people of map_layers' columns, in order
    instances: list[InstanceView] = dataclasses.field(default_factory=list)
    others: list[PersonView] = dataclasses.field(default_factory=list)  # every tracked person but the primary
    rois: list[RoiView] = dataclasses.field(default_factory=list)
    frontiers: list[tuple[NDArray, NDArray]] = dataclasses.field(default_factory=list)  # (centre, extent) world
    coverage_percent: Optional[float] = None  # share of the seen cells the gaze has reached
    events: list[tuple[float, str, str]] = dataclasses.field(default_factory=list)  # (t s, kind, text) new this frame
    search_scores: dict = dataclasses.field(default_factory=dict)  # latest slice search: level % -> {class: score}
    timings_ms: dict = dataclasses.field(default_factory=dict)
    ooi_type: str = ""
    ooi_evidence: float = 0.0  # 0..1: the type's share of all accumulated type evidence
    ooi_dwells: int = 0  # confident dwells on the type
    alert: bool = False  # the subject left with instances undiscovered
    slice_percent: float = 0.0  # the gradient slice shown (thermal.slice_percent)
    slice_points: Optional[NDArray[np.float32]] = None  # (K, 3) warm voxels inside that slice, world frame
    slice_layers: Optional[NDArray[np.float32]] = None  # (K, P) several people: those voxels' rows of map_layers
    n_discovered: int = 0

    @property
    def discovered_text(self) -> str:
        if not self.instances:
            return ""
        return f"discovered {self.n_discovered}/{len(self.instances)}"

    @property
    def up_world(self) -> NDArray[np.float64]:
        """(3,) the viewer's up (+z) expressed in the map world frame."""
        return np.asarray(self.T_display_world, np.float64)[2, :3].copy()


def display_T_world_camera(frame: Any, config: Any = None) -> NDArray[np.float64]:
    """Camera pose for display, in the engine's one fallback order (geometry.world_camera_pose): the frame's own,
    else the config's camera.T_world_camera, else a level camera 1.2 m up (not identity, so the view stands upright)."""
    return world_camera_pose(frame, None if config is None else config.camera.T_world_camera, DEFAULT_T_WORLD_CAMERA)


VIEW_FOV_Y = np.deg2rad(75.0)  # viser's (three.js's) default vertical field of view
PAGE_PX = (1366, 768)  # the page the opening view is framed for (a laptop's screen)
PANEL_PX = 350  # the control panel floats over the right of the 3D view this wide (viser's, margins included)
MARGIN = 0.12  # of the free part of the view kept clear round what matters (labels stand above the objects)


def points_of_interest(frame: Optional["Frame"], T_display_camera: NDArray) -> Optional[NDArray[np.float64]]:
    """(N, 3) viewer-frame points the opening view must show: the simulator's objects (and above them, where
    their labels stand) and the subject's head when the frame has ground truth; else the bulk of the cloud (its
    5th to 95th percentile box: stray far returns and the back wall's corners left out). None: no frame."""
    if frame is None:
        return None
    if frame.truth is not None:
        pts = np.array([np.asarray(o.position_camera, np.float64) for o in frame.truth.objects]
                       + [np.asarray(frame.truth.T_camera_head, np.float64)[:3, 3]])
    else:
        d = frame.depth
        step = max(1, d.shape[1] // 80)
        vv, uu = np.nonzero(d[::step, ::step] > 0)
        if len(vv) < 10:
            return None
        cam = unproject_pixels(np.stack([uu, vv], axis=1) * step, d[::step, ::step][vv, uu], frame.intrinsics)
        lo, hi = np.percentile(cam, 5, axis=0), np.percentile(cam, 95, axis=0)
        pts = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    disp = pts @ T_display_camera[:3, :3].T + T_display_camera[:3, 3]
    if frame.truth is not None and frame.truth.objects:  # the last point is the head
        disp = np.vstack([disp, disp[:-1] + [0.0, 0.0, 0.3]])  # the objects' labels, drawn above them
    return disp


def view_ndc(points: NDArray, eye: NDArray, target: NDArray, *, fov_y: float = VIEW_FOV_Y,
             aspect: float = PAGE_PX[0] / PAGE_PX[1]) -> NDArray[np.float64]:
    """(N, 2) normalised device coordinates (x right, y up, -1..1 across the page) of viewer-frame points seen by
    a z-up camera at `eye` looking at `target` (as viser's initial camera); inf for a point behind it."""
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    rel = np.asarray(points, float) - eye
    z = rel @ f
    t = np.tan(fov_y / 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.stack([(rel @ r) / (z * t * aspect), (rel @ u) / (z * t)], axis=1)
    out[z <= 0.05] = np.inf
    return out


def free_ndc_box(page_px: tuple[int, int] = PAGE_PX, panel_px: int = PANEL_PX) -> tuple[float, float]:
    """(x_min, x_max) in NDC of the part of the page the panel leaves free (y spans -1..1)."""
    return -1.0, 2.0 * (page_px[0] - panel_px) / page_px[0] - 1.0


def default_viewpoint(frame: Optional["Frame"], T_display_camera: NDArray, *, fov_y: float = VIEW_FOV_Y,
                      page_px: tuple[int, int] = PAGE_PX, panel_px: int = PANEL_PX) -> tuple[NDArray, NDArray]:
    """(eye, target), (3,) each in the viewer frame (z up), of the 3D view's opening camera.

    It looks from the sensor's side, raised about 30 degrees, at what matters (points_of_interest: the objects
    and the subject, or the bulk of the cloud), from as near as shows all of it inside the part of the page that
    the control panel leaves free, with a margin; the camera is panned so that this part, not the page, is
    centred on it (face-search-room-facing's bottles sat under the panel and off the bottom edge when the
    view was centred on the page). No nearer than 2.2 m: a table's objects stay in their room."""
    R, p = T_display_camera[:3, :3], T_display_camera[:3, 3]
    forward = R[:, 2]
    pts = points_of_interest(frame, T_display_camera)
    if pts is None:
        centre = p + 2.5 * forward
    else:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
    back = centre - p
    back[2] = 0.0
    n = np.linalg.norm(back)
    back = back / n if n > 1e-6 else np.array([1.0, 0.0, 0.0])  # a sensor looking straight down: any side
    look = 0.87 * back - np.array([0.0, 0.0, 0.5])  # the viewing direction, 30 degrees down
    look /= np.linalg.norm(look)
    right = np.cross(look, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, look)
    aspect, t = page_px[0] / page_px[1], np.tan(fov_y / 2)
    x_min, x_max = free_ndc_box(page_px, panel_px)
    cx, half_w, half_h = (x_min + x_max) / 2, (x_max - x_min) / 2 * (1 - MARGIN), 1 - MARGIN
    dist = 2.2
    for _ in range(60):  # 2.2 m up to about 30 m in 5 % steps: the nearest distance where everything fits
        eye = centre - dist * look
        if pts is None:
            return eye, centre
        for _ in range(4):  # pan (eye and target together) until the points' box is centred in the free part
            ndc = view_ndc(pts, eye, eye + look, fov_y=fov_y, aspect=aspect)
            lo, hi = ndc.min(axis=0), ndc.max(axis=0)
            z = float(np.median((pts - eye) @ look))
            eye = eye + ((lo[0] + hi[0]) / 2 - cx) * z * t * aspect * right + (lo[1] + hi[1]) / 2 * z * t * up
        ndc = view_ndc(pts, eye, eye + look, fov_y=fov_y, aspect=aspect)
        if np.all(np.abs(ndc[:, 0] - cx) <= half_w) and np.all(np.abs(ndc[:, 1]) <= half_h):
            break
        dist *= 1.05
    target = eye + dist * look
    return eye, target


def project_box(T_camera_world: NDArray, intrinsics: Intrinsics, center_world: NDArray,
                size: float) -> Optional[tuple[int, int, int, int]]:
    """Pixel box (u0, v0, u1, v1) of a cube of side `size` m centred at a world point; None when behind the
    camera or outside the image."""
    c = T_camera_world[:3, :3] @ np.asarray(center_world, np.float64) + T_camera_world[:3, 3]
    if c[2] <= 0.05:
        return None
    u, v = (float(x) for x in project(c[None], intrinsics)[0])
    hu, hv = intrinsics.fx * size / 2 / c[2], intrinsics.fy * size / 2 / c[2]
    u0, v0 = max(0, int(u - hu)), max(0, int(v - hv))
    u1, v1 = min(intrinsics.width - 1, int(u + hu)), min(intrinsics.height - 1, int(v + hv))
    return (u0, v0, u1, v1) if u1 > u0 and v1 > v0 else None


def _roi_view(roi: "ROI", frame: Any, T_camera_world: NDArray) -> RoiView:
    """An engine ROI (pixel box + world centroid) as a world box: its pixel box's size at the centroid's depth."""
    from hpt4m.thermal.slicing import roi_crop

    z = max(float((T_camera_world[:3, :3] @ roi.centroid_world + T_camera_world[:3, 3])[2]), 0.1)
    u0, v0, u1, v1 = (int(x) for x in roi.box)
    intr = frame.intrinsics
    wx, wy = (u1 - u0) * z / intr.fx, (v1 - v0) * z / intr.fy
    return RoiView(center_world=np.asarray(roi.centroid_world, np.float64), size=np.array([wx, wx, wy]),
                   box_px=(u0, v0, u1, v1), crop=roi_crop(frame.color, roi))


def _add_ooi(v: View, ooi: "OOIResult", T_camera_world: NDArray, people: Any = None) -> None:
    for inst in ooi.instances:
        v.instances.append(InstanceView(
            id=inst.id, number=inst.number, cls=inst.cls, state=inst.state, score=float(np.clip(inst.score, 0.0, 1.0)),
            center_world=np.asarray(inst.position_world, np.float64), size=np.full(3, INSTANCE_BOX),
            box_px=project_box(T_camera_world, v.frame.intrinsics, inst.position_world, INSTANCE_BOX)))
    v.n_discovered = ooi.n_discovered
    if ooi.frontiers is not None:
        v.coverage_percent = ooi.frontiers.coverage_percent
        v.frontiers = [(np.asarray(f.centroid_world, float), np.asarray(f.extent, float)) for f in ooi.frontiers.frontiers]
    v.events = [event_line(e, people) for e in ooi.events]
    if ooi.search is not None:
        v.search_scores = ooi.search.table()
    v.alert = ooi.alert
    if ooi.ooi_type is not None:
        v.ooi_type = ooi.ooi_type
        total = sum(e.score for e in ooi.evidence.values())
        ev = ooi.evidence.get(ooi.ooi_type)
        if ev is not None:
            v.ooi_evidence = float(ev.score / total) if total > 0 else 0.0
            v.ooi_dwells = ev.dwells


def view_from_result(frame: "Frame", result: Optional["FrameResult"] = None, config: Any = None, *,
                     stride: Optional[int] = None) -> View:
    """The engine's FrameResult (None: the frame alone) as what the workbench draws.

    stride: the engine's thermal.stride at this frame's size (its points each stand for a stride x stride pixel cell); default
    the config's. The frame's display pose (display_T_world_camera) puts the map world upright when the
    engine mapped without a camera pose (T_world_camera = identity: its world is the camera frame).
    """
    T_display_camera = display_T_world_camera(frame, config)
    T_world_camera = T_display_camera if result is None else np.asarray(result.T_world_camera, np.float64)
    v = View(frame=frame, T_world_camera=T_world_camera, T_display_world=T_display_camera @ invert_T(T_world_camera))
    if frame.truth is not None:
        v.true_T_camera_head = np.asarray(frame.truth.T_camera_head, np.float64)
    if result is None:
        return v
    v.pose, v.reason, v.track = result.pose, result.track.reason, result.track
    v.envelope_diameter, v.envelope_range = result.envelope_diameter, result.envelope_range
    radius = max(0.06, result.envelope_diameter / 4)
    if v.pose is not None:
        v.gaze_length = gaze_length(T_world_camera @ np.asarray(v.pose.T_camera_head, np.float64), result.points,
                                    result.envelope_range, radius=radius)
    for person in result.track.people:  # the others (the primary's pose is the map's, drawn as v.pose)
        if person.pose is None or person.pose is result.pose:
            continue
        T = np.asarray(person.pose.T_camera_head, np.float64)
        v.others.append(PersonView(person.id, T, gaze_length(T_world_camera @ T, result.points, result.envelope_range,
                                                             radius=radius), person_color(person.id), person.source))
    if stride is None:  # the stride the map sampled this frame with (thermal.stride_scaling)
        stride = effective_stride(config.thermal, frame.intrinsics) if config is not None else 1
    v.pixel_heat = heat_image(frame.depth.shape, result.point_uv, result.point_heat, stride)
    v.map_points, v.map_heat, v.map_colors = result.voxel_centres, result.voxel_heat, result.voxel_colors
    if result.voxel_layers is not None and len(result.layer_ids):
        v.map_layers, v.layer_ids = result.voxel_layers, list(result.layer_ids)
    if config is not None and v.map_heat is not None and len(v.map_heat):
        v.slice_percent = float(config.thermal.slice_percent)
        inside = v.map_heat >= slice_threshold(v.map_heat, v.slice_percent)
        v.slice_points = v.map_points[inside]
        if v.map_layers is not None:  # several people: which of them heated each slice voxel (hiding one hides it)
            v.slice_layers = v.map_layers[inside]
    v.timings_ms = dict(result.timings_ms)
    T_camera_world = invert_T(T_world_camera)
    v.rois = [_roi_view(r, frame, T_camera_world) for r in result.rois]
    if result.ooi is not None:
        _add_ooi(v, result.ooi, T_camera_world, None if config is None else config.people)
    return v
