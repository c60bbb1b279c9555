# Issue 13: the helmet-free subject (a real face baked onto MediaPipe's canonical face mesh) faces the
# camera 1.2 m away and sweeps yaw +-75 deg and pitch +-30 deg in a Lissajous figure (yaw period 8 s,
# pitch 11 s), so that frontal, profile, up and down views and their mixes all come round.
name: face-sweep
description: "Bare-headed subject 1.2 m from the camera, yaw +-75 deg and pitch +-30 deg (markerless tracking)."
camera:
  position: [0.6, 2.5, 1.55]
  look_at: [1.8, 2.5, 1.55]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: side_table, kind: table, position: [3.4, 4.3, 0.0], size: [1.2, 0.6, 0.75]}
  - {name: shelf, kind: shelf, position: [4.25, 1.2, 0.0], yaw_deg: 90, size: [1.0, 0.4, 1.6]}
subject:
  head: face
  face: {texture: obama, scale: [1.02, 1.05, 1.07]}  # not the canonical face: a little deeper, wider and longer
  head_height: 1.62
  body: {skin_color: [200, 145, 120], shirt_color: [60, 70, 95]}
trajectory:
  kind: yaw_pitch_sweep
  duration: 33.0
  position: [1.8, 2.5]
  yaw_deg: 180.0
  pitch_deg: 0.0
  amplitude_deg: 75.0
  period: 8.0
  pitch_amplitude_deg: 30.0
  pitch_period: 11.0
  wobble_deg: 0.8
ambient: 0.35
lights:
  - {position: [1.0, 2.5, 2.6], intensity: 0.35}
  - {position: [0.8, 1.5, 2.0], intensity: 0.3}
  - {position: [0.8, 3.5, 2.0], intensity: 0.3}
