# HPT4M defaults: every tunable of the engine and the workbench.
# Generated from hpt4m/config.py and app/settings.py by `python -m hpt4m_app.settings`; a user file (--config) overrides only the keys it names.

camera:  # The observing agent's RGB-D camera.
  depth_min: 0.4  # Nearest valid depth; closer returns are dropped. (m) [0.0..10.0]
  depth_max: 4.5  # Farthest valid depth; farther returns are dropped. (m) [0.1..20.0]
  T_world_camera: null  # Camera pose in the map's world frame as 16 numbers (row-major 4x4); null = identity unless the source gives a pose per frame.

tracker:  # Head pose tracking: which tracker runs, the settings every tracker shares, one section per tracker.
  kind: helmet  # Which tracker runs (a name registered in hpt4m.tracking). [helmet | aruco | face]
  filter:  # The One-Euro filter on position and rotation, shared by every tracker.
    enabled: true  # Smooth the pose with a One-Euro filter.
    min_cutoff: 2.0  # One-Euro cutoff frequency at rest (lower = less jitter). (Hz) [0.01..100.0]
    beta: 4.0  # One-Euro speed coefficient (higher = less lag when moving). [0.0..1000.0]
    d_cutoff: 1.0  # One-Euro cutoff frequency of the speed estimate. (Hz) [0.01..100.0]
  limits:  # What a head can do: poses beyond these are rejected, by every tracker that checks them.
    max_turn_rate_deg: 900.0  # Fastest plausible head rotation; faster jumps are rejected. (deg/s) [10.0..5000.0]
    max_head_speed: 3.0  # Fastest plausible head translation; faster jumps are rejected. (m/s) [0.1..50.0]
    max_tilt_deg: 75.0  # Largest angle of the head's up axis from the camera's up (-y) axis. (deg) [5.0..180.0]
    lost_after: 0.5  # Time without an accepted pose after which the previous pose no longer constrains the fit (and the filter starts afresh). (s) [0.0..10.0]
  max_people: 4  # Most people tracked at once (issue 24; the face tracker: the nearest ones, the rest counted as left out). 1: one person, as before. [1..16]
  helmet:  # The orange six-ball helmet tracker (kind: helmet).
    ball_radius: 0.0335  # Marker ball radius (a tennis ball). (m) [0.005..0.2]
    balls: [{color: yellow, name: front, position: [0.165, 0.0, 0.04]}, {color: yellow, name: left, position: [0.0, 0.165, 0.04]}, {color: yellow, name: back, position: [-0.165, 0.0, 0.04]}, {color: yellow, name: right, position: [0.0, -0.165, 0.04]}, {color: yellow, name: crown, position: [0.0, 0.0, 0.215]}, {color: blue, name: face, position: [0.125, 0.0, 0.16]}]  # Helmet model: the marker balls in the head frame.
    search_downscale: 4  # Downscale factor of the image for the orange helmet search. [1..16]
    orange_hsv_min: [4, 110, 50]  # Helmet orange: lowest [hue, saturation, value] (OpenCV HSV).
    orange_hsv_max: [21, 255, 255]  # Helmet orange: highest [hue, saturation, value] (OpenCV HSV).
    yellow_hsv_min: [23, 90, 50]  # Yellow balls: lowest [hue, saturation, value] (OpenCV HSV).
    yellow_hsv_max: [42, 255, 255]  # Yellow balls: highest [hue, saturation, value] (OpenCV HSV).
    blue_hsv_min: [96, 110, 30]  # Blue ball: lowest [hue, saturation, value] (OpenCV HSV).
    blue_hsv_max: [132, 255, 255]  # Blue ball: highest [hue, saturation, value] (OpenCV HSV).
    helmet_size_min: 0.12  # Smallest plausible extent of the orange helmet blob. (m) [0.01..2.0]
    helmet_size_max: 0.55  # Largest plausible extent of the orange helmet blob. (m) [0.05..5.0]
    roi_pad: 0.12  # Margin round the helmet blob so the ROI holds the balls. (m) [0.0..1.0]
    iris: true  # Adaptive 'iris' colour thresholds that follow auto-exposure, learned from recent balls.
    iris_rate: 0.25  # Weight of the newest frame in the iris colour statistics (EMA). [0.0..1.0]
    periscope_radius: 0.24  # Periscope filter: blue is only searched this close to a found yellow ball. (m) [0.02..1.0]
    spacing_tolerance: 0.03  # Largest mismatch of a ball-to-ball distance against the model. (m) [0.001..0.2]
    max_fit_residual: 0.014  # Largest RMS residual of the rigid fit to the helmet model. (m) [0.001..0.2]
    negative_evidence: true  # Score pose hypotheses by the balls they put plainly in view that the frame shows absent (the blue face ball tells front from back when it is not seen).
    shell_radius: 0.14  # Negative evidence: radius of the sphere standing in for the helmet shell, which hides the balls behind it. (m) [0.01..0.5]
    shell_centre: [0.0, 0.0, 0.04]  # Negative evidence: centre [x, y, z] of that sphere in the head frame.
  aruco:  # ArUco markers on the helmet or on head-worn glasses (kind: aruco).
    dictionary: DICT_4X4_50  # cv2.aruco predefined dictionary of the markers.
    marker_length: 0.06  # Side of one ArUco marker's black square. (m) [0.005..1.0]
    markers: [{id: 0, position: [0.17, 0.0, 0.06], yaw_deg: 0.0}]  # ArUco markers on the helmet/glasses: id, centre [x, y, z] in the head frame, and the heading (about head z, 0 = facing forward) of the marker's outward normal.
  face:  # Markerless head pose from the face (MediaPipe detector and 468 landmarks), lifted through depth; depth-only
    detector: full  # Face detector on a cold start: full (full-range, faces to about 2 m) or short (short-range, faster, none beyond about 1.6 m). [full | short]
    detector_min_score: 0.5  # Lowest face detection score. [0.01..1.0]
    threads: 2  # LiteRT threads per model. [1..16]
    roi_scale: 1.5  # Landmark crop side as a multiple of the face's extent (MediaPipe: 1.5). [1.0..3.0]
    min_presence: 0.5  # Lowest landmark presence score; below it the face is lost and the detector runs (the score is ~1 on any face, so it does not grade the landmarks). [0.0..1.0]
    redetect_every: 1  # While depth carries the pose, look for the face again every this many frames (3 saves time; on face-sweep it also kept depth-only stretches longer). [1..100]
    redetect_max_yaw_deg: 60.0  # While depth carries the pose, the detector and landmarks run (the detector on a crop round the head) only when the depth pose turns the face less than this from the camera (70: the same poses on face-sweep, with landmark runs that were all refused as turned). (deg) [10.0..180.0]
    max_face_yaw_deg: 55.0  # Beyond this yaw of the face from the camera the landmarks are not trusted (past the landmark model's range) and depth alone carries the pose. (deg) [10.0..90.0]
    cold_start_yaw_deg: 35.0  # Tracking starts only from a face within this yaw of the camera (the landmarks of a profile under-estimate its turn, and there is no head model yet to check them on). (deg) [0.0..90.0]
    refine_yaw_deg: 35.0  # A face turned further than this from the camera is refined by ICP against the head model (its landmarks under-estimate large turns). (deg) [0.0..90.0]
    refine_yaw_only: true  # That ICP refinement corrects only the turn about the head's vertical axis (what the landmarks under-estimate); the face's own pitch and roll stand (false: ICP's, which carry the drift of the depth-only stretch before: face-sweep 3.1° mean, p95 7.8° instead of 2.6° / 7.2°).
    reacquire_max_deg: 180.0  # Back from depth-only, the face is taken again only when its pose is within this of the depth fit's (180: always). 20 helps a smooth head that turns with its body (the tests' render) but on face-sweep it held a drifted depth fit: 8.6° mean instead of 3.7°. (deg) [1.0..180.0]
    lift_window: 5  # Side of the depth window whose median lifts a landmark. (px) [1..15]
    lift_min_valid: 0.6  # Share of that window that must have a depth return (holes). [0.0..1.0]
    lift_max_spread: 0.03  # Largest 20-80 percentile depth range in that window (edges). (m) [0.001..0.5]
    visible_cos: 0.2  # Landmarks whose surface normal makes a cosine below this with the view ray are culled before the depth fit (the far nose wing at large yaw). [-1.0..1.0]
    trim_rounds: 4  # Rounds of the trimmed Kabsch fit. [0..20]
    trim_floor: 0.01  # A landmark is dropped when its residual exceeds max(this, the median). (m) [0.001..0.1]
    min_depth_landmarks: 20  # Fewest lifted, visible landmarks for a depth fit. [4..468]
    max_fit_rms: 0.012  # Largest RMS residual of the depth fit. (m) [0.001..0.1]
    scale_frames: 10  # Depth fits that measure the subject's scale (canonical face -> this face) before it is held. [1..1000]
    default_scale: 1.0  # Subject scale used before it is measured (and for colour-only poses). [0.5..2.0]
    head_centre: [0.0, 0.02, -0.03]  # Head centre (the head frame's origin) in canonical face coordinates [x left, y up, z out of the face] at scale 1. (m)
    flat_ratio: 0.35  # A face whose lifted landmarks lie closer to a plane than this share of the relief the same landmarks have on the canonical face is a photo or a screen, not a head: no pose. [0.0..1.0]
    color_only: true  # With no depth on the face (or depth not registered to colour), give the colour-only pose at color_only_confidence instead of no pose.
    color_only_confidence: 0.3  # Confidence of a colour-only pose. [0.0..1.0]
    depth_only: true  # Keep tracking from depth (ICP against the head model) when the face turns away.
    depth_only_max_range: 3.0  # Beyond this distance depth alone gives no pose: the head's depth noise (about 13 mm at 3 m, 18 mm at 3.5 m on a Kinect v1) lets ICP slide round (face-sweep-3m5-720p: 88° mean over the depth-only frames). (m) [0.5..20.0]
    depth_only_max_time: 30.0  # Longest run of depth-only frames before the tracker gives up. (s) [0.0..3600.0]
    head_radius: 0.12  # Depth points within this distance of the head centre belong to the head. 0.15 took in the neck, which stays with the body while the head pitches, and depth-only stretches drifted in pitch: face-sweep 2.6° mean, p95 7.2° instead of 1.4° / 2.7°. (m) [0.05..0.5]
    body_cue: false  # The shoulders below the head join the depth model, so that the body's shape keeps front and back apart when the face is away (for a smooth, nearly round head); it assumes the head stays in line with the body, and on face-sweep (the head turning on a still body) it held the pose to the body, 20-45° off. Off: the head alone (face, ears, hair) carries the ICP.
    body_reach: 0.3  # Body cue: shoulder points within this distance of the head's vertical axis. (m) [0.05..1.0]
    body_drop: 0.4  # Body cue: shoulder points down to this far below the head centre. (m) [0.1..1.5]
    model_voxel: 0.008  # Voxel of the head model built from depth. (m) [0.002..0.05]
    model_max_points: 3000  # Most points kept in the head model. [100..100000]
    model_every: 3  # Add the head's depth points to the model every this many face-tracked frames. [1..100]
    icp_max_distance: 0.02  # ICP correspondence distance. (m) [0.002..0.2]
    icp_points: 800  # Most depth points of the head registered per frame. [50..100000]
    icp_iterations: 10  # ICP iterations per frame (15 cost a third more ICP time for no better pose on face-sweep). [1..200]
    icp_min_fitness: 0.6  # Share of the head's depth points the model must explain for a depth-only pose. [0.0..1.0]
    icp_grow: true  # Grow the head model with depth-only fits (the back of the head is never seen while the face is tracked).
    walk_prior: true  # While the face is not seen and the head's track shows the subject walking, a depth-only pose facing more than walk_max_deg from the walking direction is turned to face it (people look where they walk; side-on, ICP on a round head can slide the wrong way).
    walk_min_speed: 0.3  # Walking prior: the head's speed across its vertical axis that counts as walking. (m/s) [0.05..3.0]
    walk_max_deg: 50.0  # Walking prior: largest angle between a depth-only pose's heading and the walking direction before the prior turns it. (deg) [0.0..180.0]
    walk_window: 0.3  # Walking prior: the head track's length the velocity is fitted over. (s) [0.1..5.0]
    walk_confidence: 0.15  # Confidence of a pose the walking prior turned (a guess from the body's motion). [0.0..1.0]
    confidence_range: 1.5  # Up to this distance a pose's confidence is its fit's; beyond it, it falls as range / distance (depth noise grows with the square of distance). (m) [0.1..10.0]
    walk_weight: 0.7  # Walking prior: within walk_max_deg, the share of the angle to the walking direction the depth-only pose is turned by (the prior fused with ICP's weak yaw: 0 = only the gate). [0.0..1.0]
    walk_max_tilt_deg: 25.0  # Walking prior: a depth-only pose whose up axis is tilted more than this from the head's usual up (from the face-tracked frames) is set upright. (deg) [0.0..180.0]
    body_prior: true  # Track the shoulders (body_reach, body_drop) by ICP on a model of their own; while depth alone carries the head, its ICP starts from the last pose moved by the body's motion (a subject who turns round or walks off turns the head with the body; a head turning on a still body starts where it was).
    walk_body_icp: true  # While the subject walks (the head's track) or turns round (the shoulders' ICP, body_turn_deg) and depth alone carries the pose, and for walk_window after, the ICP registers the head with the shoulders (a second model, built alongside the head's): the head goes with the body, and a far head alone, seen side-on, slides round (face-walk-out test scene: 1.7° mean instead of 44°).
    body_turn_deg: 1.5  # A body turning by more than this from one frame to the next (the shoulders' ICP) is turning round, the head with it: the shoulders join the head's ICP, as when walking. (deg) [0.0..90.0]
    people_detect_every: 5  # Several people: the detector looks over the whole frame for faces not yet tracked every this many frames (every frame while someone is held or nobody is tracked). [1..300]
    people_hold: 2.0  # Several people: a person not seen (hidden behind someone, out of view) keeps their id this long before the track is dropped. (s) [0.0..60.0]
    people_reid_window: 30.0  # Several people: a dropped person who comes back within this time gets their old id back when their appearance (colours of face, hair and clothes) matches. (s) [0.0..3600.0]
    people_reid_max_distance: 0.45  # Several people: largest Bhattacharyya distance between appearance histograms (0 same, 1 disjoint) for a returning person to get an old id. [0.0..1.0]
    people_merge_distance: 0.26  # Several people: two heads closer than this keep their ids but their poses are flagged low-confidence ("depth merged with person N" in the detail): their depth merges (the head points of depth-only tracking reach head_radius round each head, and the shoulders touch). (m) [0.05..1.0]
    people_same_head_distance: 0.22  # Several people: two heads closer than this are one (heads are about 0.16 m wide): a track whose pose lands this near another person's head took their face and is held instead, and a new track this near a tracked person is that person twice. (m) [0.02..1.0]
    people_merged_confidence: 0.2  # Several people: the most confidence of a pose whose head is within people_merge_distance of another person's. [0.0..1.0]
    people_body_every: 1  # Several people: while a person's face is tracked, their shoulders are registered (and the body model grown) on every this many head-model updates (model_every) only (1: every one, as with one person alone); depth-only frames follow the body every frame. 3 cut the track stage on duo-search-room by ~3 ms and on trio-crossing by ~7 ms, but trio-crossing's depth-only poses were worse (quinn 3.2-3.6° mean against 1.9-2.8° over runs). [1..100]
    people_model_refresh: 0.0  # Several people: while a person's face is tracked, their shoulders' and head-and-shoulders' point models (body_prior, walk_body_icp) estimate their normals again (the costliest step of a face-tracked frame) only once the points that joined since exceed this share of the model; their ICP registers to the model as it was until then (0: whenever points join, as with one person alone; always so on depth-only frames). 0.05 cut the track stage on duo-search-room by 3-4 ms a frame (CPU), but on trio-crossing quinn was tracked on 0.94-0.95 of the frames in 2 of 4 runs (0.99 in every run without it), so it is off. [0.0..1.0]
    people_depth_return: true  # Several people: a known person (back by appearance, or held) whose face is back but turned past cold_start_yaw_deg restarts from depth alone: the head model built while they were tracked is registered by ICP to the depth round the head, from turns on the side the landmarks see the face turned to, and the fit with the smallest residual that explains icp_min_fitness of the head's depth and faces the camera is taken, at people_return_confidence, until a face within cold_start_yaw_deg confirms it (trio-crossing's rory: tracked on 0.85 of the head-visible frames instead of 0.76-0.78; depth alone hardly tells a far round head's turn, the restart is 20-26° off there). Off: such a person waits for a frontal face.
    people_return_confidence: 0.2  # Several people: the most confidence of a pose from that depth-only restart until a face confirms it. [0.0..1.0]

thermal:  # Temporal thermal map on a world-frame voxel grid.
  voxel_size: 0.03  # Edge of one heat voxel. (m) [0.005..0.5]
  heat_rate: 0.34  # Heat gained per second on the gaze centre line (1/rate s to full). (1/s) [0.0..10.0]
  cool_rate: 0.34  # Heat lost per second outside the gaze envelope. (1/s) [0.0..10.0]
  envelope_diameter: 0.5  # Diameter of the cylindrical gaze envelope. (m) [0.05..3.0]
  slice_percent: 75.0  # Gradient slice: keep voxels with heat >= (1 - s/100) * max heat. (%) [1.0..100.0]
  mode: thermal  # Map kind: thermal (heat and cool, centre-weighted), accumulated (visited or not, no decay), instant (the current envelope only). [thermal | accumulated | instant]
  pose: tracked  # Head pose that drives the map: tracked (the tracker) or truth (simulator ground truth, to separate tracking from mapping errors). [tracked | truth]
  max_range: 4.0  # Gaze envelope length from the head. (m) [0.1..20.0]
  rim_weight: 0.2  # Heating weight at the envelope rim (1 on the centre line). [0.0..1.0]
  periphery_cooling: true  # Inside the envelope a voxel of weight w gains heat_rate * w and loses cool_rate * (1 - w) * heat per second: it relaxes toward heat_rate * w / (cool_rate * (1 - w)) (capped at 1), so the centre line still heats to full in 1/heat_rate s while the periphery settles low instead of saturating over a long dwell. Off: every envelope voxel only gains heat_rate * w.
  falloff_power: 2.0  # Shape of the weight between centre and rim: rim + (1 - rim) * (1 - r/R)**power (1 = linear; higher keeps the hot core narrow). [0.1..10.0]
  falloff: power  # Weight profile across the envelope: power (rim + (1 - rim) * (1 - r/R)**falloff_power; 1 = linear, 2 = quadratic) or gaussian (rim + (1 - rim) * exp(-r**2 / (2 * falloff_width**2)): a narrow hot core on what the gaze line hits) or flat (1 within falloff_core of the centre line, then the power profile to the rim: the whole visible cap of an attended object heats evenly). [power | gaussian | flat]
  falloff_width: 0.08  # Gaussian falloff: the core's standard deviation. (m) [0.005..2.0]
  falloff_core: 0.05  # Flat falloff: radius of the core round the centre line where the weight is 1. (m) [0.0..1.5]
  live_time: 0.6  # A voxel observed this recently is still present: it heats in the envelope though this frame's pixel sampling missed it (the sampling grid shifts each frame). (s) [0.0..10.0]
  sample_jitter: true  # Shift the stride's sampling grid every frame so that, over stride**2 frames, every pixel reaches the map (small objects get all their voxels).
  free_margin: 0.1  # A warm voxel the camera now sees through (the measured surface at least this far behind it, round its pixel) was transient, e.g. a person passing: its heat is cleared. (m) [0.0..5.0]
  max_dt: 0.2  # Longest time step applied at once; a pause longer than this counts as this. (s) [0.001..10.0]
  motion_weighting: true  # Scale heating down while the head turns fast (fixations heat, saccade-like turns do not).
  motion_threshold_deg: 60.0  # Head angular speed below which heating is full (Tobii I-VT uses 30-100). (deg/s) [0.0..1000.0]
  motion_falloff_deg: 60.0  # Speed above the threshold over which heating falls linearly to zero. (deg/s) [0.1..1000.0]
  occlusion: visibility  # Line-of-sight test: visibility (head-to-point segment checked against the depth image), nearest-blob (the thesis: nearest blob to the head wins), none (x-ray heat), or a strategy registered with hpt4m.thermal.occlusion.register_occlusion. [visibility | nearest-blob | none]
  occlusion_step: 0.03  # Spacing of the samples along each head-to-point segment in the visibility test. (m) [0.005..0.5]
  occlusion_no_return: free  # What a no-return depth pixel means to the visibility test: free (nothing within depth_max) or unknown (blocks). [free | unknown]
  occlusion_memory: 2.0  # Map voxels observed this recently block the line of sight (with this frame's points, in the head's first-surface test). (s) [0.0..3600.0]
  occlusion_margin: 0.07  # Samples stop this far before the target point (clear of its own surface). (m) [0.0..1.0]
  occlusion_head_margin: 0.3  # Samples nearer the head than this are ignored (the helmet and head). (m) [0.0..2.0]
  occlusion_tolerance: 0.03  # A sample closer than this to the measured surface (or behind it) is blocked. (m) [0.0..1.0]
  occlusion_surface_gap: 0.1  # First-surface test from the head: a voxel more than this behind the nearest map surface along its line of sight is hidden (larger spares an object's base from the table top just in front of it). (m) [0.0..2.0]
  occlusion_backface: 0.0  # Back-face test: a voxel whose mean surface normal (from the depth image, averaged over frames) makes a cosine below this with the direction to the head faces away from him and gets no heat (the far face of a box, the back of a bottle the camera sees from the side); -1 turns the test off. [-1.0..1.0]
  occlusion_backface_core: 0.15  # The back-face test spares voxels within this distance of the gaze line: there a back face is the far side of the fixated object itself (the camera may see nothing else of it when the subject faces the camera), and attention takes in the object whole. 0: no exception. (m) [0.0..1.0]
  occlusion_shadow_near: 0.25  # Within this distance of a target the visibility test lets its line of sight through space deeper than occlusion_shadow_band behind the measured surface (the shadow a tall object casts from the camera over the air in front of a flat one behind it); 0: all space behind a surface blocks. (m) [0.0..2.0]
  occlusion_shadow_band: 0.1  # Depth behind a measured surface that counts as the inside of its solid (blocks) near a target; see occlusion_shadow_near. (m) [0.0..2.0]
  occlusion_body_reach: 1.5  # Behind the subject's own body (as the camera sees it) space counts as free only within this distance of his head (what lies right in front of his face); farther the camera has not looked there, and a line of sight through it is blocked. (m) [0.0..20.0]
  occlusion_background: true  # The camera remembers the depth it last measured at each pixel not covered by the subject; behind his body the visibility test reads that background (behind it blocks, in front is free) instead of occlusion_body_reach, which applies only where no background has been seen yet. A moving camera re-projects it into each new view.
  stride: 4  # Pixel stride when unprojecting the depth image into the map (4 at 640x480 still puts a point in every 3 cm voxel out to about 4 m); counted at 640x480 when stride_scaling is area. (px) [1..16]
  stride_scaling: area  # How stride follows the depth image's size: area (stride counts at 640x480; a W x H frame is sampled every round(stride * sqrt(W * H / (640 * 480))) pixels, 1..16, so 848x480 and 1280x720 send about as many rays into the map as 640x480; a smaller frame keeps stride), none (stride is in pixels at every size). [area | none]
  confidence_weight: true  # Scale each frame's heating by the head pose's confidence (0..1): none at or below confidence_floor, rising linearly to full at confidence_full, so a guessed pose adds little heat. Off: every pose heats fully.
  confidence_floor: 0.2  # Pose confidence at or below which a frame adds no heat (confidence_weight). [0.0..1.0]
  confidence_full: 0.6  # Pose confidence from which a frame heats fully (confidence_weight); at or below confidence_floor the weight steps from 0 to 1 at the floor. [0.0..1.0]
  body_radius: 0.4  # With subject_mask: column, points within this radius of the head, or of the vertical column below it, are the subject's own and get no heat (the OOI candidates' subject test reads it too). (m) [0.0..2.0]
  subject_mask: silhouette  # Which points are the subject's own (no heat; the visibility test sees through them): column = the ball of body_radius round the head and the vertical column below it; silhouette = the depth-continuous region grown from the head, cut at depth jumps, the floor and level surfaces (hpt4m/thermal/silhouette.py). [column | silhouette]
  up_camera: [0.0, -1.0, 0.0]  # Up direction in the camera frame (a level camera: -y) for the body column, used when no camera pose is known; with a camera pose the world is taken as z-up (ROS, the simulator).
  max_voxels: 2000000  # Map size cap; beyond it the coldest least-recently-seen voxels are dropped. [1000..50000000]
  roi_padding: 8  # Padding round each ROI's box. (px) [0..200]
  roi_min_voxels: 3  # Clusters with fewer hot voxels give no ROI. [1..100000]
  cold_threshold: 0.01  # Heat below this shows the camera colour instead of the palette. [0.0..1.0]

ooi:  # Objects of interest: classifiers, slice search and the OOI map.
  classifier: classic  # Classifier that names the attended object. [classic | onnx]
  model: static/models/ooi.onnx  # ONNX classifier model: static/... names a shipped one, else absolute or relative to the working folder; its card (classes, input size, normalisation) is the same name with .yaml.
  onnx_threads: 2  # onnxruntime intra-op threads of the ONNX classifier. [1..64]
  classic_min_fraction: 0.03  # Classic classifier: smallest red/green blob, as a fraction of the crop area, that counts as an object. [0.0..1.0]
  classic_bottle_aspect: 1.8  # Classic classifier: long/short side ratio of a green blob's box at and above which it fully scores as a bottle (the green cup is about 1.2). [1.0..10.0]
  stage: true  # Run the OOI stage (slice search, OOI map, candidates, frontiers) in the engine.
  slice_levels: [100.0, 80.0, 60.0, 40.0, 20.0]  # Slice search: gradient-slice levels whose hottest ROI is classified; slice_select picks the winning level and class. (%)
  slice_select: tightest  # Slice search: which level wins. tightest: the tightest level whose best class scores at least confident_score (the hottest core is what the subject attends; looser levels only when it is not recognised), else the best score; best: the highest score at any level (a confident neighbour in a loose slice outscores the attended object). [tightest | best]
  search_mode: async  # Slice search off the frame loop (async: a worker takes the latest ROI) or in it (sync: for tests and evaluations). [async | sync]
  search_every: 3  # Frames between slice-search requests. (frames) [1..1000]
  search_max_lag: 0.25  # Async slice search: when the running search's frame is this much source time older than the frame now, the frame loop waits for it rather than dropping requests (a slow machine then plays slower, and no confident run breaks; keep it under dwell_gap). (s) [0.0..10.0]
  search_masked: false  # Slice search: grey out the ROI box pixels outside the hot cluster before classifying (off: whole boxes, which scored better on synthetic:clustered).
  snap_to_objects: true  # Slice search: crop the object candidates a level's hot pixels touch (their own outlines, planes removed) instead of the hot region's box, which at a tight level may hold only a part of the object.
  crop_context: 0.0  # Slice search: grow each ROI box by this fraction of its longer side before cropping (a tight slice picks the object but may hold only a part of it). [0.0..2.0]
  confident_score: 0.5  # A classification counts as type evidence at or above this score. [0.0..1.0]
  dwell_time: 1.0  # A confident run this long is a dwell (type evidence); an instance current this long is discovered. (s) [0.0..60.0]
  dwell_gap: 0.5  # A dwell or current run survives gaps up to this long. (s) [0.0..10.0]
  type_min_dwells: 1  # Confident dwells a class needs before it can be the subject's OOI type. [1..100]
  candidate_every: 90  # Frames between object-candidate passes over the agent's own view (a still camera's candidates are stable; a moving one also starts a pass on candidate_move or candidate_turn_deg). (frames) [1..100000]
  candidate_move: 0.15  # A moving camera starts a new candidate pass once it has moved this far since the last pass (passes merge into the instances by world position). (m) [0.01..100.0]
  candidate_turn_deg: 10.0  # ... or turned this far since the last pass. (deg) [0.1..360.0]
  candidate_max_lag: 2.0  # Async candidate pass: when the running pass's frame is this much source time older than the frame now, the frame loop waits for it (instances that arrive late miss the attention before they arrive). (s) [0.0..60.0]
  candidate_process: true  # Async candidate pass: run its plane fits and clustering in a process of its own. Open3D holds the GIL through them (about 300 ms a pass), which on the stage's thread delayed a served frame by up to 0.6 s; off: that thread, no child.
  candidate_stride: 2  # Pixel stride of the candidate point cloud. (px) [1..16]
  candidate_voxel: 0.02  # Voxel averaging of the candidate cloud. (m) [0.005..0.2]
  plane_distance: 0.015  # RANSAC plane inlier distance (floor, walls, table tops are removed). (m) [0.001..0.2]
  plane_noise_at_1m: 0.002  # Plane band growth with range squared (depth noise): a far wall's slab is removed whole. (m) [0.0..0.1]
  plane_min_points: 200  # Planes with fewer voxels end the plane removal. [10..1000000]
  max_planes: 12  # Most planes removed. [0..100]
  cluster_eps: 0.05  # DBSCAN neighbourhood of the candidate clustering. (m) [0.005..1.0]
  cluster_min_points: 8  # DBSCAN core size, and the smallest candidate, in voxels. [1..10000]
  candidate_min_size: 0.04  # Smallest candidate (largest side). (m) [0.0..5.0]
  candidate_max_size: 0.5  # Largest candidate (largest side). (m) [0.01..10.0]
  candidate_depth_max: 6.0  # Farthest depth used for candidates. (m) [0.1..20.0]
  candidate_min_score: 0.5  # Candidates scoring less than this make no instance. [0.0..1.0]
  instance_radius: 0.3  # Candidates this close to an instance of their class are that instance; evaluation matches truth objects within it too. (m) [0.01..5.0]
  instance_overlap: 0.1  # Candidates this close to an instance of any class are that instance (one object classified differently by two passes); farther only the class decides, so neighbours on a cluttered table stay apart. (m) [0.0..5.0]
  dwell_instances: true  # A confident dwell on a class with no instance of it within instance_radius (and none of any class within instance_overlap) makes one at the attended hot cluster's centre, once a candidate pass has run: an object the agent's own view cannot separate (a flat tool on the table, half hidden behind another) is still an instance.
  current_radius: 0.15  # Hot-slice voxels this close to an instance (and nearer it than any other) are its. (m) [0.01..2.0]
  current_share: 0.25  # The instance whose voxels hold the largest share of the hot slice's heat is current when that share is at least this (one instance: a hot slice on one object of a cluster also covers part of its neighbours). [0.0..1.0]
  current_slice: 50.0  # Gradient slice that counts as the subject's hot slice for instance states. (%) [1.0..100.0]
  current_min_heat: 0.2  # Hot-slice voxels also need at least this heat (a cooling map is not attention). [0.0..1.0]
  lost_alert_after: 3.0  # Subject out of view this long while instances are undiscovered raises the alert. (s) [0.0..600.0]
  frontier_cell: 0.2  # Cell of the frontier grid (reached vs seen). (m) [0.02..2.0]
  frontier_every: 30  # Frames between frontier updates. (frames) [1..100000]

source:  # Readers' allocation limits: a header claiming a larger image or record is refused before memory is allocated.
  max_image_pixels: 50000000  # Largest image (width x height) a reader decodes; a header claiming more is refused. 50 Mpx holds every RGB-D sensor's frame many times over. (px) [1000..2000000000]
  max_record_bytes: 268435456  # Largest single record or message a reader loads (one ONI frame, one bag message); a header claiming more is refused. (bytes) [1024..17179869184]
  stall_after: 5.0  # A source that gives no frame for this long is reported stalled (a status line and an event) until frames return. (s) [0.1..3600.0]

people:  # Who the tracked people are: names, roles and merges, by tracker id (an id not listed is a participant).
  roster: []  # The people marked so far: {id, name, role, same_as} each.

server:  # The viser workbench.
  host: 127.0.0.1  # Address to bind; another than loopback (0.0.0.0) shares the page on the network under the LAN rules: viewing and control need the tokens `serve` prints (docs/hardening.md).
  port: 8080  # TCP port of the workbench page. [1..65535]
  network_rules: auto  # Who may view and control: auto (loopback: the first browser controls; any other address: the LAN rules), lan (the LAN rules on any address, loopback too). [auto | lan]
  public_view: false  # Under the LAN rules, let anyone who reaches the port watch read-only without the view token (control still needs the control token); also: serve --public-view.
  max_clients: 8  # Most pages (websocket clients) connected at once; one more gets a 'workbench is full' page instead of slowing everyone down. [1..256]
  source: 'synthetic:search-room'  # Source played when `hpt4m serve` gets none (in a loop).
  scenes: []  # Simulator scenes the browser's source picker offers (names in configs/scenes/); empty: every shipped scene.
  recordings_dir: recordings  # Folder whose recordings the source picker offers, and where record writes.
  output_dir: output  # Folder for snapshots (PLY + PNG + parameters) and saved configs.
  training_dir: training  # Folder for captured ROI crops, DIR/CLASS/*.png, as train-ooi reads them.
  models_dir: models  # Folder of trained .onnx classifiers (train-ooi --out) the Model dropdown offers, with static/models/ and output_dir.
  tracker_process: true  # Run a built-in head tracker in a process of its own while serving and in process: its Python work then takes no GIL from the engine, UI and server threads (on 2 cores the workbench kept 30 fps with it, 25 without).
  reconnect_interval: 1.0  # Seconds between attempts to reopen a live camera that stopped or was unplugged (the map and OOIs are kept meanwhile). (s) [0.1..60.0]
  color_mode: thermal  # Cloud colouring: heat over the camera colours, camera colours, or heat only. [thermal | rgb | heat]
  heat_color: heat  # Heat voxels with several people: the heat palette, or each in the colour of the person whose layer is hottest there (fading towards the background where cooler). No effect for one person. [heat | by person]
  point_size: 0.012  # Size of one displayed point. (m) [0.001..0.1]
  decimation: 0  # Display pixel stride; 0 = automatic, keeping at most max_points points. (px) [0..16]
  max_points: 100000  # Automatic decimation keeps the displayed cloud at or under this many points. [1000..2000000]
  max_update_hz: 30.0  # Most browser updates per second; the engine runs at the source's rate regardless. (Hz) [1.0..120.0]
  geometry_hz: 5.0  # Most point-geometry resends per second when the depth changes (colours update every time). (Hz) [0.1..60.0]
  events_shown: 12  # Events the log panel shows, newest first. [1..200]
  yaw_window: 10.0  # Seconds of tracked/true yaw the plot shows. (s) [1.0..120.0]
  ros2:  # The ROS 2 bridge (`serve --ros2`): results as ROS 2 topics over DDS, for nodes on rmw_cyclonedds_cpp.
    enabled: false  # Publish /tf, /tf_static, /hpt4m/head_pose, /hpt4m/thermal, /hpt4m/ooi and /hpt4m/events (`serve --ros2` sets it).
    domain_id: -1  # DDS domain (ROS 2's ROS_DOMAIN_ID); -1: the ROS_DOMAIN_ID environment variable, 0 when unset. [-1..232]
    dds_config: ''  # Cyclone DDS XML configuration (a file, file:// URI or XML text); empty: CYCLONEDDS_URI or Cyclone's defaults.
    interface: ''  # Network interface the DDS participant keeps to (e.g. lo, eth0); empty: dds_config's or Cyclone's choice.
    world_frame: world  # tf frame of the map (the world); set it to your map frame when the camera pose comes from your tf tree.
    camera_frame: hpt4m_camera  # tf frame of the camera (optical axes: x right, y down, z forward).
    head_frame: hpt4m_head  # tf frame of the tracked head (x along the gaze).
  foxglove:  # The live Foxglove bridge (`serve --foxglove`): foxglove-sdk's WebSocket server beside the workbench.
    enabled: false  # Start the Foxglove WebSocket server with `hpt4m serve` (also: serve --foxglove).
    host: 127.0.0.1  # Address to bind; another than loopback shares it on the network, where a client needs the view or control token in its URL (?token=; docs/hardening.md).
    port: 8765  # TCP port of the Foxglove WebSocket server (Foxglove's default). [1..65535]
    cloud_hz: 5.0  # Most /cloud (current point cloud) messages per second. (Hz) [0.1..60.0]
    thermal_hz: 2.0  # Most /thermal (the thermal map as a VoxelGrid) messages per second. (Hz) [0.1..60.0]
    scene_hz: 5.0  # Most /ooi (OOI boxes) updates per second. (Hz) [0.1..60.0]
    backlog: 1024  # Messages queued per client; a slower client loses the oldest (and the engine never waits for it). [8..100000]
