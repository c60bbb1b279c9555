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

ooi:  # Objects of interest: classifiers, slice search and the OOI map.
  classifier: classic  # Classifier that names the attended object. [classic | onnx]

server:  # The viser workbench.
  host: 127.0.0.1  # Address to bind; 0.0.0.0 shares the page on the network (no login!).
  port: 8080  # TCP port of the workbench page. [1..65535]
