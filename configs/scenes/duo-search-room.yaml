# Issue 24: two markerless searchers in one room, the camera facing them (face-search-room-facing's camera on the
# window wall, brought down and nearer, so both faces are 2.2-2.4 m from it: docs/distance.md). Four green bottles:
# - bottle_a on box_a (alex's side): found by alex alone;
# - bottle_b on box_b (blake's side): found by blake alone;
# - bottle_shared on box_m between them: found by both, alex first;
# - bottle_missed on the cabinet at the back wall: in the camera's view (between the two, over their shoulders),
#   behind both searchers, looked at by nobody (the one the team misses).
# The boxes stand between the searchers and the camera, lower than the faces, so every look is towards it.
# Intended looks (trajectory kind search; times from the compiled timeline, hpt4m.sim.trajectory, to 0.01 s):
#   alex:  bottle_a 1.00-5.00, bottle_shared 7.33-11.33, bottle_a 12.33-15.33, bottle_shared 16.33-21.33,
#          bottle_a 22.33-30.00
#   blake: bottle_b 1.00-7.00, bottle_b 9.33-15.33 (from a step nearer the middle), bottle_shared 16.33-22.33,
#          bottle_b 23.33-30.00
#   joint attention: both on bottle_shared 16.33-21.33 (5.0 s); first attention to bottle_shared: alex 7.33, blake 16.33
#   then both walk out of view, alex to the left, blake to the right: alex's head leaves it at ~32.6 s, blake's at
#   ~33.6 s, so the subject-left alert (ooi.lost_alert_after 3 s) comes at ~36.6 s with bottle_missed undiscovered;
#   alex never attended bottle_b, blake never bottle_a. The first 30 s render as they did before the exit was added.
# Faces: only two photos are baked (obama, biden: static/sim/face/), one each; they differ also in hair, height,
# face scale and shirt.
name: duo-search-room
description: "Two bare-headed searchers facing the camera 2.2-2.4 m away: each finds their own bottle, both find the shared one (joint attention 16.3-21.3 s), nobody finds the fourth."
camera:
  position: [4.85, 2.3, 1.7]
  look_at: [2.5, 2.3, 1.3]
room:
  size: [5.0, 4.6, 2.8]
sensor:
  iris: {enabled: true}
  range: {max_range: 6.0}
furniture:
  - {name: box_a, kind: box, position: [3.35, 3.05, 0.0], size: [0.35, 0.45, 1.2]}
  - {name: box_m, kind: box, position: [3.35, 2.3, 0.0], size: [0.35, 0.45, 1.2]}
  - {name: box_b, kind: box, position: [3.35, 1.55, 0.0], size: [0.35, 0.45, 1.2]}
  - {name: cabinet, kind: box, position: [0.35, 2.3, 0.0], size: [0.4, 0.8, 1.5]}
  - {name: chair, kind: chair, position: [1.0, 0.8, 0.0], yaw_deg: 45, size: [0.45, 0.45, 0.9]}
objects:
  - {name: bottle_a, cls: green_bottle, position: [3.35, 3.05, 1.2]}
  - {name: bottle_shared, cls: green_bottle, position: [3.35, 2.3, 1.2]}
  - {name: bottle_b, cls: green_bottle, position: [3.35, 1.55, 1.2]}
  - {name: bottle_missed, cls: green_bottle, position: [0.35, 2.3, 1.5]}
subjects:
  - name: alex
    head: face
    face: {texture: obama, hair_color: [38, 32, 30], scale: [1.02, 1.05, 1.07]}
    head_height: 1.68
    body: {shirt_color: [60, 75, 120], trousers_color: [50, 50, 58], skin_color: [152, 97, 83]}
    trajectory:
      kind: search
      duration: 39.0
      position: [2.6, 3.0]
      yaw_deg: 0.0
      walk_speed: 0.6
      transition: 1.0
      wobble_deg: 1.0
      seed: 7
      waypoints:
        - {position: [2.6, 3.0], look_at: bottle_a, dwell: 4.0}
        - {position: [2.7, 2.7], look_at: bottle_shared, dwell: 4.0}
        - {position: [2.7, 2.7], look_at: bottle_a, dwell: 3.0}
        - {position: [2.7, 2.7], look_at: bottle_shared, dwell: 5.0}
        - {position: [2.7, 2.7], look_at: bottle_a, dwell: 8.0}
        - {position: [2.7, 4.3]}  # out of the camera's view, to the left
  - name: blake
    head: face
    face: {texture: biden, hair_color: [185, 182, 175], scale: [1.0, 0.97, 1.0]}
    head_height: 1.78
    body: {shirt_color: [140, 60, 45], trousers_color: [80, 70, 55], skin_color: [221, 164, 138]}
    trajectory:
      kind: search
      duration: 39.0
      position: [2.6, 1.6]
      yaw_deg: 0.0
      walk_speed: 0.6
      transition: 1.0
      wobble_deg: 1.0
      seed: 11
      waypoints:
        - {position: [2.6, 1.6], look_at: bottle_b, dwell: 6.0}
        - {position: [2.7, 1.9], look_at: bottle_b, dwell: 6.0}
        - {position: [2.7, 1.9], look_at: bottle_shared, dwell: 6.0}
        - {position: [2.7, 1.9], look_at: bottle_b, dwell: 8.0}
        - {position: [2.7, 0.3]}  # out of the camera's view, to the right
ambient: 0.35
lights:
  - {position: [1.8, 2.3, 2.6], intensity: 0.3}
  - {position: [3.8, 2.3, 2.6], intensity: 0.3}
  - {position: [4.4, 1.2, 2.2], intensity: 0.25}
  - {position: [4.4, 3.4, 2.2], intensity: 0.25}
lamps:
  - {name: window, position: [4.99, 2.0, 1.5], size: [0.02, 1.0, 0.9], radiance: 3.5}
