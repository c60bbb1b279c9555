# Thesis 3.6.1: periodic 30-degree yaw sweeps from centre to the left, subject ~2 m from the camera,
# facing away and to the side so that three or more balls are in view.
name: yaw-sweep
description: "Periodic 30 deg yaw sweep (thesis 3.6.1), subject 2 m from the camera, facing away/sideways."
camera:
  position: [0.6, 2.5, 1.35]
  look_at: [2.6, 2.5, 1.35]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: side_table, kind: table, position: [3.4, 4.3, 0.0], size: [1.2, 0.6, 0.75]}
  - {name: shelf, kind: shelf, position: [4.25, 1.2, 0.0], yaw_deg: 90, size: [1.0, 0.4, 1.6]}
subject:
  head_height: 1.62
trajectory:
  kind: yaw_sweep
  duration: 30.0
  position: [2.6, 2.5]
  yaw_deg: 45.0
  amplitude_deg: 30.0
  period: 6.0
  wobble_deg: 0.8
ambient: 0.35
lights:
  - {position: [2.0, 2.5, 2.6], intensity: 0.35}
  - {position: [3.6, 1.5, 2.6], intensity: 0.3}
  - {position: [0.8, 3.2, 2.0], intensity: 0.3}
