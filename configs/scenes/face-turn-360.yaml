# Issue 13: the helmet-free subject turns 360 deg in place, three times (12 s a turn), 1.3 m from the
# camera: the face comes round, goes to profile, shows the back of the head (hair) and comes back.
# The window on the back wall can drive the auto-exposure (sensor.iris.enabled: true).
name: face-turn-360
description: "Bare-headed subject turns 360 deg in place (12 s a turn), 1.3 m from the camera (markerless tracking)."
camera:
  position: [0.6, 2.5, 1.55]
  look_at: [1.9, 2.5, 1.5]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: table, kind: table, position: [3.4, 4.2, 0.0], size: [1.2, 0.7, 0.75]}
  - {name: chair, kind: chair, position: [3.4, 3.6, 0.0], yaw_deg: 90, size: [0.45, 0.45, 0.9]}
objects:
  - {name: bottle_1, cls: green_bottle, position: [3.2, 4.2, 0.75]}
  - {name: ball_1, cls: red_ball, position: [3.6, 4.3, 0.75]}
subject:
  head: face
  face: {texture: obama, scale: [1.02, 1.05, 1.07]}  # not the canonical face: a little deeper, wider and longer
  head_height: 1.62
  body: {skin_color: [200, 145, 120], shirt_color: [60, 70, 95]}
trajectory:
  kind: turn
  duration: 36.0
  position: [1.9, 2.5]
  yaw_deg: 180.0
  period: 12.0
  wobble_deg: 1.0
ambient: 0.35
lights:
  - {position: [1.2, 2.5, 2.6], intensity: 0.35}
  - {position: [3.0, 1.5, 2.6], intensity: 0.3}
  - {position: [0.8, 3.2, 2.0], intensity: 0.3}
lamps:
  - {name: window, position: [4.49, 1.3, 1.5], size: [0.02, 1.0, 1.0], radiance: 3.5, on_intervals: [[12.0, 24.0]]}
