# Thesis 3.6.4: human bench test. Red ball (left) and green bottle (right) are the looked-at targets;
# extra objects stand round them, and a cardboard box hides a green cup from the subject (the camera,
# off to the right, still sees it). X-ray trap: the camera sees the floor under the bench, right
# below the looked-at objects.
name: bench
description: "Bench with red ball, green bottle, extra objects and a box hiding a cup (thesis 3.6.4)."
camera:
  position: [1.2, 0.6, 1.5]
  look_at: [3.3, 2.5, 0.9]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: bench, kind: bench, position: [3.6, 2.5, 0.0], size: [0.5, 1.8, 0.75]}
  - {name: cardboard_box, kind: box, position: [3.45, 2.0, 0.75], size: [0.3, 0.3, 0.35]}
objects:
  - {name: ball, cls: red_ball, position: [3.6, 3.1, 0.75]}
  - {name: bottle, cls: green_bottle, position: [3.6, 1.5, 0.75]}
  - {name: paddle, cls: paddle, position: [3.55, 2.65, 0.75], yaw_deg: 30}
  - {name: screwdriver, cls: screwdriver, position: [3.5, 3.35, 0.75], yaw_deg: 80}
  - {name: hidden_cup, cls: green_cup, position: [3.75, 1.85, 0.75]}
subject:
  head_height: 1.62
trajectory:
  kind: look_targets
  duration: 40.0
  position: [2.6, 2.5]
  targets: [ball, bottle]
  dwell: 4.0
  transition: 1.2
  wobble_deg: 0.8
ambient: 0.35
lights:
  - {position: [2.0, 2.5, 2.6], intensity: 0.35}
  - {position: [3.6, 1.5, 2.6], intensity: 0.3}
  - {position: [1.0, 1.0, 2.0], intensity: 0.3}
