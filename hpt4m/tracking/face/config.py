"""Settings of the face tracker (`tracker.kind: face`), under `tracker.face.*`."""

from __future__ import annotations

from dataclasses import dataclass

from ...schema import param


@dataclass
class FaceTrackerConfig:
    """Markerless head pose from the face (MediaPipe detector and 468 landmarks), lifted through depth; depth-only
    continuation (ICP against a head model built while the face was tracked) when the face turns away."""

    detector: str = param("full", "Face detector on a cold start: full (full-range, faces to about 2 m) or short "
                          "(short-range, faster, none beyond about 1.6 m).", choices=("full", "short"))
    detector_min_score: float = param(0.5, "Lowest face detection score.", min=0.01, max=1.0)
    threads: int = param(2, "LiteRT threads per model.", min=1, max=16)
    roi_scale: float = param(1.5, "Landmark crop side as a multiple of the face's extent (MediaPipe: 1.5).", min=1.0, max=3.0)
    min_presence: float = param(0.5, "Lowest landmark presence score; below it the face is lost and the detector runs "
                                "(the score is ~1 on any face, so it does not grade the landmarks).", min=0.0, max=1.0)
    redetect_every: int = param(1, "While depth carries the pose, look for the face again every this many frames (3 "
                                "saves time; on face-sweep it also kept depth-only stretches longer).", min=1, max=100)
    redetect_max_yaw_deg: float = param(60.0, "While depth carries the pose, the detector and landmarks run (the detector on "
                                        "a crop round the head) only when the depth pose turns the face less than this "
                                        "from the camera (70: the same poses on face-sweep, with landmark runs that were "
                                        "all refused as turned).",
                                        min=10.0, max=180.0, unit="deg")
    max_face_yaw_deg: float = param(55.0, "Beyond this yaw of the face from the camera the landmarks are not trusted (past the "
                                    "landmark model's range) and depth alone carries the pose.", min=10.0, max=90.0, unit="deg")
    cold_start_yaw_deg: float = param(35.0, "Tracking starts only from a face within this yaw of the camera (the landmarks "
                                      "of a profile under-estimate its turn, and there is no head model yet to check them "
                                      "on).", min=0.0, max=90.0, unit="deg")
    refine_yaw_deg: float = param(35.0, "A face turned further than this from the camera is refined by ICP against the "
                                  "head model (its landmarks under-estimate large turns).", min=0.0, max=90.0, unit="deg")
    refine_yaw_only: bool = param(True, "That ICP refinement corrects only the turn about the head's vertical axis (what "
                                  "the landmarks under-estimate); the face's own pitch and roll stand (false: ICP's, which "
                                  "carry the drift of the depth-only stretch before: face-sweep 3.1° mean, p95 7.8° "
                                  "instead of 2.6° / 7.2°).")
    reacquire_max_deg: float = param(180.0, "Back from depth-only, the face is taken again only when its pose is within "
                                     "this of the depth fit's (180: always). 20 helps a smooth head that turns with its "
                                     "body (the tests' render) but on face-sweep it held a drifted depth fit: 8.6° mean "
                                     "instead of 3.7°.", min=1.0, max=180.0, unit="deg")
    lift_window: int = param(5, "Side of the depth window whose median lifts a landmark.", min=1, max=15, unit="px")
    lift_min_valid: float = param(0.6, "Share of that window that must have a depth return (holes).", min=0.0, max=1.0)
    lift_max_spread: float = param(0.03, "Largest 20-80 percentile depth range in that window (edges).", min=0.001, max=0.5, unit="m")
    visible_cos: float = param(0.2, "Landmarks whose surface normal makes a cosine below this with the view ray are "
                               "culled before the depth fit (the far nose wing at large yaw).", min=-1.0, max=1.0)
    trim_rounds: int = param(4, "Rounds of the trimmed Kabsch fit.", min=0, max=20)
    trim_floor: float = param(0.01, "A landmark is dropped when its residual exceeds max(this, the median).", min=0.001, max=0.1, unit="m")
    min_depth_landmarks: int = param(20, "Fewest lifted, visible landmarks for a depth fit.", min=4, max=468)
    max_fit_rms: float = param(0.012, "Largest RMS residual of the depth fit.", min=0.001, max=0.1, unit="m")
    scale_frames: int = param(10, "Depth fits that measure the subject's scale (canonical face -> this face) before "
                              "it is held.", min=1, max=1000)
    default_scale: float = param(1.0, "Subject scale used before it is measured (and for colour-only poses).", min=0.5, max=2.0)
    head_centre: list = param([0.0, 0.020, -0.030], "Head centre (the head frame's origin) in canonical face coordinates "
                              "[x left, y up, z out of the face] at scale 1.", unit="m")
    flat_ratio: float = param(0.35, "A face whose lifted landmarks lie closer to a plane than this share of the relief the "
                              "same landmarks have on the canonical face is a photo or a screen, not a head: no pose.",
                              min=0.0, max=1.0)
    color_only: bool = param(True, "With no depth on the face (or depth not registered to colour), give the colour-only "
                             "pose at color_only_confidence instead of no pose.")
    color_only_confidence: float = param(0.3, "Confidence of a colour-only pose.", min=0.0, max=1.0)
    depth_only: bool = param(True, "Keep tracking from depth (ICP against the head model) when the face turns away.")
    depth_only_max_range: float = param(3.0, "Beyond this distance depth alone gives no pose: the head's depth noise (about 13 mm "
                                        "at 3 m, 18 mm at 3.5 m on a Kinect v1) lets ICP slide round (face-sweep-3m5-720p: "
                                        "88° mean over the depth-only frames).", min=0.5, max=20.0, unit="m")
    depth_only_max_time: float = param(30.0, "Longest run of depth-only frames before the tracker gives up.", min=0.0, max=3600.0, unit="s")
    head_radius: float = param(0.12, "Depth points within this distance of the head centre belong to the head. 0.15 took "
                               "in the neck, which stays with the body while the head pitches, and depth-only stretches "
                               "drifted in pitch: face-sweep 2.6° mean, p95 7.2° instead of 1.4° / 2.7°.", min=0.05,
                               max=0.5, unit="m")
    body_cue: bool = param(False, "The shoulders below the head join the depth model, so that the body's shape keeps "
                           "front and back apart when the face is away (for a smooth, nearly round head); it assumes the head "
                           "stays in line with the body, and on face-sweep (the head turning on a still body) it held the "
                           "pose to the body, 20-45° off. Off: the head alone (face, ears, hair) carries the ICP.")
    body_reach: float = param(0.3, "Body cue: shoulder points within this distance of the head's vertical axis.", min=0.05, max=1.0, unit="m")
    body_drop: float = param(0.4, "Body cue: shoulder points down to this far below the head centre.", min=0.1, max=1.5, unit="m")
    model_voxel: float = param(0.008, "Voxel of the head model built from depth.", min=0.002, max=0.05, unit="m")
    model_max_points: int = param(3000, "Most points kept in the head model.", min=100, max=100000)
    model_every: int = param(3, "Add the head's depth points to the model every this many face-tracked frames.", min=1, max=100)
    icp_max_distance: float = param(0.02, "ICP correspondence distance.", min=0.002, max=0.2, unit="m")
    icp_points: int = param(800, "Most depth points of the head registered per frame.", min=50, max=100000)
    icp_iterations: int = param(10, "ICP iterations per frame (15 cost a third more ICP time for no better pose on "
                                "face-sweep).", min=1, max=200)
    icp_min_fitness: float = param(0.6, "Share of the head's depth points the model must explain for a depth-only pose.", min=0.0, max=1.0)
    icp_grow: bool = param(True, "Grow the head model with depth-only fits (the back of the head is never seen while the "
                           "face is tracked).")
    walk_prior: bool = param(True, "While the face is not seen and the head's track shows the subject walking, a depth-only "
                             "pose facing more than walk_max_deg from the walking direction is turned to face it (people "
                             "look where they walk; side-on, ICP on a round head can slide the wrong way).")
    walk_min_speed: float = param(0.3, "Walking prior: the head's speed across its vertical axis that counts as walking.",
                                  min=0.05, max=3.0, unit="m/s")
    walk_max_deg: float = param(50.0, "Walking prior: largest angle between a depth-only pose's heading and the walking "
                                "direction before the prior turns it.", min=0.0, max=180.0, unit="deg")
    walk_window: float = param(0.3, "Walking prior: the head track's length the velocity is fitted over.", min=0.1, max=5.0, unit="s")
    walk_confidence: float = param(0.15, "Confidence of a pose the walking prior turned (a guess from the body's motion).",
                                   min=0.0, max=1.0)
    confidence_range: float = param(1.5, "Up to this distance a pose's confidence is its fit's; beyond it, it falls as "
                                    "range / distance (depth noise grows with the square of distance).", min=0.1, max=10.0, unit="m")
    walk_weight: float = param(0.7, "Walking prior: within walk_max_deg, the share of the angle to the walking direction the "
                               "depth-only pose is turned by (the prior fused with ICP's weak yaw: 0 = only the gate).",
                               min=0.0, max=1.0)
    walk_max_tilt_deg: float = param(25.0, "Walking prior: a depth-only pose whose up axis is tilted more than this from the "
                                     "head's usual up (from the face-tracked frames) is set upright.", min=0.0, max=180.0, unit="deg")
    body_prior: bool = param(True, "Track the shoulders (body_reach, body_drop) by ICP on a model of their own; while depth "
                             "alone carries the head, its ICP starts from the last pose moved by the body's motion (a "
                             "subject who turns round or walks off turns the head with the body; a head turning on a "
                             "still body starts where it was).")
    walk_body_icp: bool = param(True, "While the subject walks (the head's track) or turns round (the shoulders' ICP, "
                                "body_turn_deg) and depth alone carries the pose, and for walk_window after, the ICP "
                                "registers the head with the shoulders (a second model, built alongside the head's): the "
                                "head goes with the body, and a far head alone, seen side-on, slides round (face-walk-out "
                                "test scene: 1.7° mean instead of 44°).")
    body_turn_deg: float = param(1.5, "A body turning by more than this from one frame to the next (the shoulders' ICP) is "
                                 "turning round, the head with it: the shoulders join the head's ICP, as when walking.",
                                 min=0.0, max=90.0, unit="deg")
    # several people (tracker.max_people > 1 or more than one face in view; hpt4m.tracking.face.people)
    people_detect_every: int = param(5, "Several people: the detector looks over the whole frame for faces not yet tracked "
                                     "every this many frames (every frame while someone is held or nobody is tracked).",
                                     min=1, max=300)
    people_hold: float = param(2.0, "Several people: a person not seen (hidden behind someone, out of view) keeps their "
                               "id this long before the track is dropped.", min=0.0, max=60.0, unit="s")
    people_reid_window: float = param(30.0, "Several people: a dropped person who comes back within this time gets their old "
                                      "id back when their appearance (colours of face, hair and clothes) matches.",
                                      min=0.0, max=3600.0, unit="s")
    people_reid_max_distance: float = param(0.45, "Several people: largest Bhattacharyya distance between appearance "
                                            "histograms (0 same, 1 disjoint) for a returning person to get an old id.",
                                            min=0.0, max=1.0)
    people_merge_distance: float = param(0.26, "Several people: two heads closer than this keep their ids but their poses "
                                         "are flagged low-confidence (\"depth merged with person N\" in the detail): their "
                                         "depth merges (the head points of depth-only tracking reach head_radius round "
                                         "each head, and the shoulders touch).", min=0.05, max=1.0, unit="m")
    people_same_head_distance: float = param(0.22, "Several people: two heads closer than this are one (heads are about "
                                             "0.16 m wide): a track whose pose lands this near another person's head "
                                             "took their face and is held instead, and a new track this near a tracked "
                                             "person is that person twice.", min=0.02, max=1.0, unit="m")
    people_merged_confidence: float = param(0.2, "Several people: the most confidence of a pose whose head is within "
                                            "people_merge_distance of another person's.", min=0.0, max=1.0)
    people_body_every: int = param(1, "Several people: while a person's face is tracked, their shoulders are registered "
                                   "(and the body model grown) on every this many head-model updates (model_every) "
                                   "only (1: every one, as with one person alone); depth-only frames follow the body "
                                   "every frame. 3 cut the track stage on duo-search-room by ~3 ms and on "
                                   "trio-crossing by ~7 ms, but trio-crossing's depth-only poses were worse (quinn "
                                   "3.2-3.6° mean against 1.9-2.8° over runs).", min=1, max=100)
    people_model_refresh: float = param(0.0, "Several people: while a person's face is tracked, their shoulders' and "
                                        "head-and-shoulders' point models (body_prior, walk_body_icp) estimate their "
                                        "normals again (the costliest step of a face-tracked frame) only once the points "
                                        "that joined since exceed this share of the model; their ICP registers to the "
                                        "model as it was until then (0: whenever points join, as with one person alone; "
                                        "always so on depth-only frames). 0.05 cut the track stage on duo-search-room by "
                                        "3-4 ms a frame (CPU), but on trio-crossing quinn was tracked on 0.94-0.95 of the "
                                        "frames in 2 of 4 runs (0.99 in every run without it), so it is off.",
                                        min=0.0, max=1.0)
    people_depth_return: bool = param(True, "Several people: a known person (back by appearance, or held) whose face is "
                                      "back but turned past cold_start_yaw_deg restarts from depth alone: the head model "
                                      "built while they were tracked is registered by ICP to the depth round the head, "
                                      "from turns on the side the landmarks see the face turned to, and the fit with the "
                                      "smallest residual that explains icp_min_fitness of the head's depth and faces the "
                                      "camera is taken, at people_return_confidence, until a face within "
                                      "cold_start_yaw_deg confirms it (trio-crossing's rory: tracked on 0.85 of the "
                                      "head-visible frames instead of 0.76-0.78; depth alone hardly tells a far round "
                                      "head's turn, the restart is 20-26° off there). Off: such a person waits for a "
                                      "frontal face.")
    people_return_confidence: float = param(0.2, "Several people: the most confidence of a pose from that depth-only "
                                            "restart until a face confirms it.", min=0.0, max=1.0)
