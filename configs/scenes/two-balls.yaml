# Thesis 3.6.3: the subject alternately looks at a left and a right red ball on a bench.
name: two-balls
description: "Alternate looks at a left and a right red ball on a bench (thesis 3.6.3)."
camera:
  position: [0.6, 2.1, 1.4]
  look_at: [3.0, 2.5, 1.1]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: bench, kind: bench, position: [3.7, 2.5, 0.0], size: [0.5, 1.8, 0.75]}
objects:
  - {name: ball_left, cls: red_ball, position: [3.7, 3.1, 0.75]}
  - {name: ball_right, cls: red_ball, position: [3.7, 1.9, 0.75]}
subject:
  head_height: 1.62
trajectory:
  kind: look_targets
  duration: 40.0
  position: [2.7, 2.5]
  targets: [ball_left, ball_right]
  dwell: 4.0
  transition: 1.2
  wobble_deg: 0.8
ambient: 0.35
lights:
  - {position: [2.0, 2.5, 2.6], intensity: 0.35}
  - {position: [3.6, 1.5, 2.6], intensity: 0.3}
  - {position: [0.8, 3.2, 2.0], intensity: 0.3}
