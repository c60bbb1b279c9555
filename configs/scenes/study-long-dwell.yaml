# A study's condition (docs/attention-science.md, "Studies"): two red balls and a green bottle 40 cm apart on a
# table (the classic classifier names both classes, so each object is an instance), looked at in turn with long
# dwells (3.0 s each). study-short-dwell and study-long-dwell differ only in the dwell, so a study of the two
# finds the dwell difference; tests/metrics/study_scenes.py varies trajectory.seed (the wobble) and the dwell a
# little per participant to make a study of many trials.
name: study-long-dwell
description: "Study condition: three objects looked at in turn, 3.0 s dwells (batch + study demo)."
camera:
  position: [0.5, 2.5, 1.35]
  look_at: [1.9, 2.5, 0.95]
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: table, kind: table, position: [1.6, 2.5, 0.0], size: [0.8, 1.2, 0.75]}
objects:
  - {name: ball_left, cls: red_ball, position: [1.5, 2.1, 0.75]}
  - {name: bottle, cls: green_bottle, position: [1.5, 2.5, 0.75]}
  - {name: ball_right, cls: red_ball, position: [1.5, 2.9, 0.75]}
subject:
  head_height: 1.3
trajectory:
  kind: look_targets
  duration: 20.0
  position: [2.35, 2.5]
  targets: [ball_left, bottle, ball_right]
  dwell: 3.0
  transition: 1.0
  wobble_deg: 0.6
ambient: 0.35
lights:
  - {position: [1.6, 2.5, 2.6], intensity: 0.4}
  - {position: [3.0, 1.5, 2.6], intensity: 0.3}
  - {position: [0.6, 3.0, 2.0], intensity: 0.25}
