"""Per-frame data handed between the stages: frames, intrinsics, ground truth, head poses.

Conventions (see README "Conventions"): metres and seconds; the camera frame is OpenCV's
(x right, y down, z forward); the head frame is x forward (gaze), y left, z up; quaternions
are (w, x, y, z); pixels are (u, v) = (column, row); depth 0 marks "no return".
The contracts between the stages live here: the frame, the tracker's result, the thermal map's ROI, the OOI
stage's result and protocol, and the engine's FrameResult that collects them. Stages keep their own internal
dataclasses (slice-search levels, OOI instances) in their modules.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping, Optional, Protocol

import numpy as np
from numpy.typing import NDArray

from .config import ThermalConfig

if TYPE_CHECKING:
    from .ooi.classify import Classifier
    from .ooi.events import OOIEvent
    from .ooi.frontiers import FrontierResult
    from .ooi.instance_map import Instance, TypeEvidence
    from .ooi.slice_search import SliceSearchResult


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera model of one image stream."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def K(self) -> NDArray[np.float64]:
        """(3, 3) camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def fov_deg(self) -> tuple[float, float]:
        """(horizontal, vertical) field of view in degrees."""
        return (
            float(np.degrees(2 * np.arctan(self.width / (2 * self.fx)))),
            float(np.degrees(2 * np.arctan(self.height / (2 * self.fy)))),
        )

    def scaled(self, width: int, height: int) -> "Intrinsics":
        """The same camera resampled to another resolution."""
        sx, sy = width / self.width, height / self.height
        return Intrinsics(width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy)

    @staticmethod
    def from_fov(width: int, height: int, hfov_deg: float, vfov_deg: Optional[float] = None) -> "Intrinsics":
        """Centred pinhole with the given field of view (square pixels when vfov is None)."""
        fx = width / (2 * np.tan(np.radians(hfov_deg) / 2))
        fy = fx if vfov_deg is None else height / (2 * np.tan(np.radians(vfov_deg) / 2))
        return Intrinsics(width, height, float(fx), float(fy), (width - 1) / 2, (height - 1) / 2)

    def to_dict(self) -> dict:
        return {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}


@dataclass
class ObjectTruth:
    """Ground truth for one object in the scene (simulator only)."""

    name: str  # unique instance name, e.g. "bottle_2"
    cls: str  # class name, e.g. "green_bottle"
    position_camera: NDArray[np.float64]  # (3,) centre in the camera frame, metres
    size: NDArray[np.float64]  # (3,) bounding-box extent, metres
    visible_from_head: bool  # the subject's line of sight to it is unblocked (and within view)
    visible_from_camera: bool  # some of it is in the camera image
    is_ooi: bool = True  # an object of interest (False for furniture-like distractors)


# codes of GroundTruth.pixel_owner besides the objects' indices 0..N-1
OWNER_NONE = -1  # room, furniture, lamps, no hit
OWNER_HEAD = -2  # head, helmet and balls
OWNER_BODY = -3  # the rest of the subject
# several people (issue 24): person i's head is OWNER_HEAD - 2 i and body OWNER_BODY - 2 i, so person 0 keeps the
# one-subject codes; any code <= OWNER_HEAD is someone


def owner_head(person: int) -> int:
    """pixel_owner's code for person `person`'s head (and helmet)."""
    return OWNER_HEAD - 2 * person


def owner_body(person: int) -> int:
    """pixel_owner's code for the rest of person `person`."""
    return OWNER_BODY - 2 * person


def owner_person(owner: NDArray[np.int32]) -> NDArray[np.int32]:
    """Per pixel_owner code: the person it belongs to (0, 1, ...), or -1 for objects, the room and nothing."""
    owner = np.asarray(owner)
    return np.where(owner <= OWNER_HEAD, (OWNER_HEAD - owner) // 2, -1).astype(np.int32)


@dataclass
class PersonTruth:
    """What the simulator knows about one of the people in a frame (issue 24: several participants)."""

    name: str  # the scene's subjects[i].name, stable over the scene
    index: int  # i in the scene's subjects list; pixel_owner marks this person's pixels owner_head(i), owner_body(i)
    T_camera_head: NDArray[np.float64]  # (4, 4) head frame -> camera frame
    head_visible: bool  # some of the head is in the image and not hidden behind something (or someone) else
    face_visible: bool  # head_visible, and the face turned within 90 degrees of the camera
    looking_at: Optional[str] = None  # instance this person intends to look at, if any
    gaze_point: Optional[NDArray[np.float64]] = None  # (3,) camera frame: as GroundTruth.gaze_point, for this person
    gaze_object: Optional[str] = None


@dataclass
class GroundTruth:
    """What the simulator knows about one frame."""

    T_camera_head: NDArray[np.float64]  # (4, 4) head frame -> camera frame
    T_world_camera: NDArray[np.float64]  # (4, 4) camera frame -> simulator world (z up)
    objects: list[ObjectTruth] = field(default_factory=list)
    looking_at: Optional[str] = None  # instance name the subject intends to look at, if any
    helmet_visible: bool = True
    # (H, W) int32 what each pixel shows: object index >= 0 (objects' order), OWNER_NONE (room, furniture,
    # nothing), OWNER_HEAD (the subject's head and helmet), OWNER_BODY. The simulator's own; not recorded (None
    # from recordings)
    pixel_owner: Optional[NDArray[np.int32]] = None
    # (3,) camera frame, metres: the truly fixated surface point: where the true gaze ray (head centre along head +x)
    # first meets the static world (objects, furniture, room; not the subject), or, when it passes by the object the
    # subject dwells on, that object's visible surface point nearest the ray (the eyes fixate it; hpt4m.sim.truth).
    # None: older recordings, or a ray that leaves the room unhit
    gaze_point: Optional[NDArray[np.float64]] = None
    gaze_object: Optional[str] = None  # the object that point lies on; None for room, furniture or no hit
    # every person in the scene, in the scene's subjects order (one entry for a one-subject scene, the fields
    # above repeated); empty from recordings made before issue 24
    people: list[PersonTruth] = field(default_factory=list)

    @property
    def gaze_origin(self) -> NDArray[np.float64]:
        """(3,) head centre in the camera frame."""
        return self.T_camera_head[:3, 3].copy()

    @property
    def gaze_dir(self) -> NDArray[np.float64]:
        """(3,) unit gaze direction (head +x) in the camera frame."""
        return self.T_camera_head[:3, 0].copy()


@dataclass
class Frame:
    """One RGB-D frame as every stage sees it."""

    color: NDArray[np.uint8]  # (H, W, 3) RGB
    depth: NDArray[np.float32]  # (H, W) metres; 0 marks no return
    intrinsics: Intrinsics  # of the colour image; depth shares it when registered
    timestamp: float  # seconds (source clock; monotonic within a source)
    index: int  # 0-based frame number within the source
    registered: bool = True  # depth is registered (pixel-aligned) to colour
    T_world_camera: Optional[NDArray[np.float64]] = None  # (4, 4) camera pose when the source knows it
    truth: Optional[GroundTruth] = None  # simulator ground truth
    # depth pixels that came NaN, infinite or negative (32FC1 bags, bad drivers) and were made holes (0) here
    depth_invalid: int = 0

    def __post_init__(self) -> None:
        check_frame_arrays(self.color, self.depth)
        self.depth_invalid += sanitize_depth(self)

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape  # type: ignore[return-value]


def sanitize_depth(frame: "Frame") -> int:
    """Make NaN, infinite and negative depth holes (0) in frame.depth (copied first when read-only); the count."""
    d = frame.depth
    bad = ~((d >= 0) & (d < np.inf))  # NaN compares false both ways
    n = int(np.count_nonzero(bad))
    if n:
        if not d.flags.writeable:
            d = frame.depth = d.copy()
        d[bad] = 0.0
    return n


def check_frame_arrays(color: np.ndarray, depth: np.ndarray) -> None:
    """Raise FrameError unless colour is (H, W, 3) uint8 and depth (H, W) float32 of the same size."""
    from .errors import FrameError

    if color.ndim != 3 or color.shape[2] != 3 or color.dtype != np.uint8:
        raise FrameError(f"colour image must be (H, W, 3) uint8 RGB, got {color.shape} {color.dtype}")
    if depth.ndim != 2 or depth.dtype != np.float32:
        raise FrameError(f"depth image must be (H, W) float32 metres, got {depth.shape} {depth.dtype}")
    if color.shape[:2] != depth.shape:
        raise FrameError(
            f"depth and colour sizes differ: colour {color.shape[1]}x{color.shape[0]}, "
            f"depth {depth.shape[1]}x{depth.shape[0]}; register or resize depth to the colour image first"
        )


def truth_to_dict(truth: GroundTruth) -> dict:
    """Plain-data (JSON/YAML-safe) form of ground truth, for recordings."""
    return {
        "T_camera_head": np.asarray(truth.T_camera_head).tolist(),
        "T_world_camera": np.asarray(truth.T_world_camera).tolist(),
        "looking_at": truth.looking_at,
        "helmet_visible": bool(truth.helmet_visible),
        "gaze_point": None if truth.gaze_point is None else np.asarray(truth.gaze_point).tolist(),
        "gaze_object": truth.gaze_object,
        "objects": [
            {
                "name": o.name,
                "cls": o.cls,
                "position_camera": np.asarray(o.position_camera).tolist(),
                "size": np.asarray(o.size).tolist(),
                "visible_from_head": bool(o.visible_from_head),
                "visible_from_camera": bool(o.visible_from_camera),
                "is_ooi": bool(o.is_ooi),
            }
            for o in truth.objects
        ],
    }


def truth_from_dict(d: dict) -> GroundTruth:
    """Inverse of truth_to_dict."""
    return GroundTruth(
        T_camera_head=np.asarray(d["T_camera_head"], dtype=np.float64),
        T_world_camera=np.asarray(d["T_world_camera"], dtype=np.float64),
        looking_at=d.get("looking_at"),
        helmet_visible=bool(d.get("helmet_visible", True)),
        gaze_point=None if d.get("gaze_point") is None else np.asarray(d["gaze_point"], dtype=np.float64),
        gaze_object=d.get("gaze_object"),
        objects=[
            ObjectTruth(
                name=o["name"],
                cls=o["cls"],
                position_camera=np.asarray(o["position_camera"], dtype=np.float64),
                size=np.asarray(o["size"], dtype=np.float64),
                visible_from_head=bool(o["visible_from_head"]),
                visible_from_camera=bool(o["visible_from_camera"]),
                is_ooi=bool(o.get("is_ooi", True)),
            )
            for o in d.get("objects", [])
        ],
    )


@dataclass
class HeadPose:
    """A tracked head pose in the camera frame."""

    T_camera_head: NDArray[np.float64]  # (4, 4) head frame -> camera frame
    confidence: float  # 0..1
    support: int  # features that went into the fit (helmet: balls, ArUco: markers; 0 for ground truth)
    timestamp: float  # seconds, of the frame it came from

    @property
    def position(self) -> NDArray[np.float64]:
        """(3,) head centre in the camera frame, metres."""
        return self.T_camera_head[:3, 3]

    @property
    def gaze_dir(self) -> NDArray[np.float64]:
        """(3,) unit gaze direction (head +x) in the camera frame."""
        return self.T_camera_head[:3, 0]


class TrackDetail(Protocol):
    """What one tracker saw in a frame beyond the pose (helmet balls, ArUco corners, face landmarks), able
    to describe and draw itself, so that the status panel and the overlays need not know the tracker."""

    def status_lines(self) -> list[str]:
        """Short markdown lines for the workbench's status panel."""
        ...

    def draw(self, image_rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """(H, W, 3) uint8 RGB image of the frame -> the same image (drawn on in place) with the detail."""
        ...


@dataclass
class PersonTrack:
    """One tracked person in a frame (issue 24): a stable id, their head pose (None while they are held but not
    seen), and what the pose came from."""

    id: int  # stable over the run: the same person keeps it through crossings, occlusion and re-entry
    pose: Optional[HeadPose]
    source: str = "face"  # "face" (landmarks), "depth" (depth-only ICP, face turned away) or "held" (no pose now)
    detail: Optional[TrackDetail] = None  # this person's own drawing detail
    reason: str = ""  # why there is no pose now; "" when tracked

    @property
    def confidence(self) -> float:
        return 0.0 if self.pose is None else float(self.pose.confidence)


@dataclass
class TrackResult:
    """What a tracker returns for one frame: a pose, or None with the reason, and its own detail."""

    pose: Optional[HeadPose]
    reason: str = ""  # why there is no pose ("no helmet in view", "one ball", ...); "" when tracked
    detail: Optional[TrackDetail] = None  # tracker-specific: HelmetDetail, ArucoDetail, ...; None when nothing to show
    timings_ms: dict[str, float] = field(default_factory=dict)  # per pipeline step
    # every person tracked (issue 24), ids stable; `pose` above is the primary person's (the single-person
    # pipeline's). Empty from one-person trackers (the helmet, ArUco): their one pose is the person
    people: list[PersonTrack] = field(default_factory=list)
    left_out: int = 0  # people seen but not tracked: more than tracker.max_people

    @property
    def confidence(self) -> float:
        """0..1: the pose's confidence, 0 without a pose."""
        return 0.0 if self.pose is None else float(self.pose.confidence)

    def status_lines(self) -> list[str]:
        """The status panel's lines: pose or the reason, then the detail's own."""
        if self.pose is not None:
            head = f"tracked · support **{self.pose.support}** · confidence **{self.pose.confidence:.2f}**"
        else:
            head = f"no pose{': ' + self.reason if self.reason else ''}"
        return [head] + (self.detail.status_lines() if self.detail is not None else [])

    def draw(self, image_rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The detail drawn on the image (unchanged without one)."""
        return image_rgb if self.detail is None else self.detail.draw(image_rgb)


@dataclass
class ROI:
    """One hot 3D cluster of a gradient slice, projected into the colour image."""

    box: tuple[int, int, int, int]  # (u0, v0, u1, v1) pixels, u1/v1 exclusive, padded and clipped to the image
    mask: NDArray[np.bool_]  # (v1 - v0, u1 - u0) box-local: pixels whose current point lies in the cluster
    centroid_world: NDArray[np.float64]  # (3,) heat-weighted centre of the cluster, world frame, metres
    total_heat: float  # sum of the cluster's voxel heat (ranking key)
    n_voxels: int
    slice_percent: float  # the slice level it was cut at, %
    rank: int = 0  # 0 = hottest cluster of the slice
    attention: float = 0.0  # the cluster's share of this frame's heating: envelope weights of its voxels heated now

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the box, pixels."""
        return self.box[2] - self.box[0], self.box[3] - self.box[1]


@dataclass
class OOIResult:
    """What the OOI stage made of one frame."""

    frame_index: int
    search: Optional[SliceSearchResult]  # the newest finished slice search (its own frame_index may be older)
    ooi_type: Optional[str]  # the subject's inferred object type; None until there is evidence
    evidence: dict[str, TypeEvidence]  # per class
    instances: list[Instance]  # instances of the type, with states
    n_discovered: int
    events: list[OOIEvent] = field(default_factory=list)  # events raised at this frame
    frontiers: Optional[FrontierResult] = None  # the latest frontier update
    subject_lost_s: float = 0.0  # seconds without a head pose
    alert: bool = False  # the subject left while instances are undiscovered
    candidates_frame: int = -1  # frame of the candidate pass the instances come from (-1: none yet)
    errors: list[str] = field(default_factory=list)  # worker failures (classifier errors), newest last

    @property
    def discovered_ratio(self) -> str:
        """"2/3": discovered instances of the type / all of them."""
        return f"{self.n_discovered}/{len(self.instances)}"


class OOIStageProtocol(Protocol):
    """What the engine asks of an object-of-interest stage (hpt4m.ooi.stage.OOIStage implements it; a test may
    hand Engine(ooi=...) any object with these four methods)."""

    def update(self, frame: Frame, result: FrameResult) -> OOIResult:
        """One frame, after the ROIs are cut: the stage's view of the mission so far."""
        ...

    def reset(self) -> None:
        """Forget the mission (a new source, a seek, a loop); keep any worker running."""
        ...

    def close(self) -> None:
        """Stop any worker thread; the stage is not used again."""
        ...

    def set_classifier(self, classifier: Classifier) -> None:
        """Classify with `classifier` from the next search on, keeping what the map has found."""
        ...


@dataclass
class FrameResult:
    """Everything the engine made of one frame."""

    frame: Frame
    track: TrackResult  # what the tracker said (with pose: truth, a synthetic TrackResult)
    pose: Optional[HeadPose]  # the head pose the map used, camera frame; None = the map only cooled
    T_world_camera: NDArray[np.float64]  # (4, 4) camera pose the frame was mapped with
    voxel_centres: NDArray[np.float32]  # (N, 3) warm voxels (heat > 0): each one's mean observed point, world frame, metres
    voxel_heat: NDArray[np.float32]  # (N,) their heat 0..1
    voxel_colors: NDArray[np.uint8]  # (N, 3) their display colours (thermal palette)
    points: NDArray[np.float32]  # (M, 3) current frame's subsampled cloud, world frame (subject removed)
    point_heat: NDArray[np.float32]  # (M,) heat of each current point's voxel
    point_colors: NDArray[np.uint8]  # (M, 3) display colours: palette where warm, camera colour where cold
    point_uv: NDArray[np.intp]  # (M, 2) pixel (u, v) of each current point
    rois: list[ROI]  # ROIs at the configured slice level, hottest first (the team's heat, with several people)
    # several people (issue 24): voxel_layers (N, P) each warm voxel's heat in each person's layer (the rows of
    # voxel_centres; the map's heat is their highest), layer_ids their ids in column order, person_rois each one's
    # ROIs at the slice level cut from their own layer (a Mapping that cuts each person's when first read:
    # hpt4m.thermal.slicing.CutOnRead). One person: None, [] and {}
    voxel_layers: Optional[NDArray[np.float32]] = None
    layer_ids: list[int] = field(default_factory=list)
    person_rois: Mapping[int, list[ROI]] = field(default_factory=dict)
    # per stage, ms: track, thermal, rois, ooi, and total: the step's own (a frame tracked ahead, Engine.track_ahead,
    # spent its track time on the read-ahead worker, outside total)
    timings_ms: dict[str, float] = field(default_factory=dict)
    motion_factor: float = 1.0  # heating scale from head angular speed
    envelope_diameter: float = ThermalConfig.envelope_diameter  # m, the gaze envelope this frame was mapped with
    envelope_range: float = ThermalConfig.max_range  # m, its length from the head (thermal.max_range)
    ooi: Optional[OOIResult] = None  # what the OOI stage returned, when there is one
    # what the engine had to say about this frame's input: invalid depth made holes, a timestamp that went back or
    # jumped ahead (the map's clock held or moved by thermal.max_dt only)
    notes: list[str] = field(default_factory=list)
