# HPT4M defaults: every tunable of the engine and the workbench.
# Generated from hpt4m/config.py by `python -m hpt4m.config`; a user file (--config) overrides only the keys it names.

camera:  # The observing agent's RGB-D camera.
  depth_min: 0.4  # Nearest valid depth; closer returns are dropped. (m) [0.0..10.0]
  depth_max: 4.5  # Farthest valid depth; farther returns are dropped. (m) [0.1..20.0]
  T_world_camera: null  # Camera pose in the map's world frame as 16 numbers (row-major 4x4); null = identity unless the source gives a pose per frame.

tracker:  # Head pose tracking (helmet balls, or ArUco markers).
  kind: helmet  # Which tracker runs. [helmet | aruco]
  ball_radius: 0.0335  # Marker ball radius (a tennis ball). (m) [0.005..0.2]
  balls: [{color: yellow, name: front, position: [0.165, 0.0, 0.04]}, {color: yellow, name: left, position: [0.0, 0.165, 0.04]}, {color: yellow, name: back, position: [-0.165, 0.0, 0.04]}, {color: yellow, name: right, position: [0.0, -0.165, 0.04]}, {color: yellow, name: crown, position: [0.0, 0.0, 0.215]}, {color: blue, name: face, position: [0.125, 0.0, 0.16]}]  # Helmet model: the marker balls in the head frame.

thermal:  # Temporal thermal map on a world-frame voxel grid.
  voxel_size: 0.03  # Edge of one heat voxel. (m) [0.005..0.5]
  heat_rate: 0.34  # Heat gained per second on the gaze centre line (1/rate s to full). (1/s) [0.0..10.0]
  cool_rate: 0.34  # Heat lost per second outside the gaze envelope. (1/s) [0.0..10.0]
  envelope_diameter: 0.5  # Diameter of the cylindrical gaze envelope. (m) [0.05..3.0]
  slice_percent: 75.0  # Gradient slice: keep voxels with heat >= (1 - s/100) * max heat. (%) [1.0..100.0]
  mode: thermal  # Map kind: thermal (heat and cool, centre-weighted), accumulated (visited or not, no decay), instant (the current envelope only). [thermal | accumulated | instant]
  pose: tracked  # Head pose that drives the map: tracked (the tracker) or truth (simulator ground truth, to separate tracking from mapping errors). [tracked | truth]
  max_range: 4.0  # Gaze envelope length from the head. (m) [0.1..20.0]
  rim_weight: 0.3  # Heating weight at the envelope rim (1 on the centre line, linear in between). [0.0..1.0]
  max_dt: 0.2  # Longest time step applied at once; a pause longer than this counts as this. (s) [0.001..10.0]
  motion_weighting: true  # Scale heating down while the head turns fast (fixations heat, saccade-like turns do not).
  motion_threshold_deg: 60.0  # Head angular speed below which heating is full (Tobii I-VT uses 30-100). (deg/s) [0.0..1000.0]
  motion_falloff_deg: 60.0  # Speed above the threshold over which heating falls linearly to zero. (deg/s) [0.1..1000.0]
  occlusion: visibility  # Line-of-sight test: visibility (head-to-point segment checked against the depth image), nearest-blob (the thesis: nearest blob to the head wins), none (x-ray heat). [visibility | nearest-blob | none]
  occlusion_samples: 24  # Samples per head-to-point segment in the visibility test. [2..256]
  occlusion_margin: 0.08  # Samples stop this far before the target point. (m) [0.0..1.0]
  occlusion_head_margin: 0.3  # Samples nearer the head than this are ignored (the helmet and head). (m) [0.0..2.0]
  occlusion_tolerance: 0.04  # A sample closer than this to the measured surface (or behind it) is blocked. (m) [0.0..1.0]
  stride: 2  # Pixel stride when unprojecting the depth image into the map. (px) [1..16]
  body_radius: 0.3  # Points within this radius of the head, or of the vertical column below it, are the subject's own and get no heat. (m) [0.0..2.0]
  up_camera: [0.0, -1.0, 0.0]  # World up direction in the camera frame (a level camera: -y), for the body column.
  max_voxels: 2000000  # Map size cap; beyond it the coldest least-recently-seen voxels are dropped. [1000..50000000]
  roi_padding: 8  # Padding round each ROI's box. (px) [0..200]
  roi_min_voxels: 3  # Clusters with fewer hot voxels give no ROI. [1..100000]
  cold_threshold: 0.01  # Heat below this shows the camera colour instead of the palette. [0.0..1.0]

ooi:  # Objects of interest: classifiers, slice search and the OOI map.
  classifier: classic  # Classifier that names the attended object. [classic | onnx]

server:  # The viser workbench.
  host: 127.0.0.1  # Address to bind; 0.0.0.0 shares the page on the network (no login!).
  port: 8080  # TCP port of the workbench page. [1..65535]
