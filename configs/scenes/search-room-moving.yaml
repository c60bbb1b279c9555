# Thesis 4.1: team search. Green bottles stand round a room; the subject walks in and dwells ~3 s on
# each bottle it discovers. One bottle (bottle_hidden) stands in the corner behind a storage box, a
# table and a chair, never in the subject's line of sight; the camera, on the left wall, sees all four.
# The window on the far wall drives the auto-exposure as the subject walks in front of it (thesis 5.4).
# At the end the subject walks out of the camera's view past the camera (thesis 4.1: leaving without
# having scanned the hidden bottle is what the observing agent must flag). The far bottles are 4.5-5.2 m
# from the camera, so the depth range is 6 m (an Xtion still returns depth there, with ~4 cm noise).
# The moving-camera twin of search-room.yaml: the observing robot drives slowly (3.5 cm/s) along the left
# wall, its camera on the room's far corner, while the subject searches.
name: search-room-moving
description: "Walk-and-look search (thesis 4.1) observed by a robot driving slowly along the wall."
camera:
  position: [0.25, 2.3, 1.9]
  look_at: [3.5, 2.4, 0.5]
  path:
    - {t: 0.0, position: [0.25, 1.6, 1.9]}
    - {t: 40.0, position: [0.25, 3.0, 1.9]}
room:
  size: [5.0, 4.6, 2.8]
sensor:
  iris: {enabled: true}
  range: {max_range: 6.0}
furniture:
  - {name: table_a, kind: table, position: [3.2, 4.0, 0.0], size: [1.0, 0.6, 0.75]}
  - {name: table_b, kind: table, position: [4.6, 2.8, 0.0], yaw_deg: 90, size: [0.8, 0.6, 0.75]}
  - {name: storage_box, kind: box, position: [4.6, 1.0, 0.0], size: [0.8, 0.45, 1.1]}
  - {name: table_c, kind: table, position: [4.3, 1.55, 0.0], size: [1.2, 0.55, 0.75]}
  - {name: chair, kind: chair, position: [3.5, 1.6, 0.0], yaw_deg: -90, size: [0.45, 0.45, 0.9]}
objects:
  - {name: bottle_1, cls: green_bottle, position: [3.2, 3.85, 0.75]}
  - {name: bottle_2, cls: green_bottle, position: [4.6, 3.9, 0.0]}
  - {name: bottle_3, cls: green_bottle, position: [4.6, 2.7, 0.75]}
  - {name: bottle_hidden, cls: green_bottle, position: [4.75, 0.45, 0.0]}
subject:
  head_height: 1.65
trajectory:
  kind: search
  duration: 40.0
  position: [1.2, 3.7]
  yaw_deg: 0.0
  walk_speed: 0.6
  transition: 1.0
  waypoints:
    - {position: [2.6, 3.0], look_at: bottle_1, dwell: 3.0}
    - {position: [3.6, 3.3], look_at: bottle_2, dwell: 3.0}
    - {position: [3.8, 2.1], look_at: bottle_3, dwell: 3.0}  # beside, not in, the camera's line to it
    - {position: [2.6, 2.9]}
    - {position: [1.5, 3.7]}
    - {position: [0.6, 4.3]}  # out of the camera's view, the way it came in
  wobble_deg: 1.0
ambient: 0.35
lights:
  - {position: [1.8, 2.3, 2.6], intensity: 0.3}
  - {position: [3.8, 2.3, 2.6], intensity: 0.3}
  - {position: [0.8, 2.3, 2.2], intensity: 0.3}
lamps:
  - {name: window, position: [4.99, 2.0, 1.5], size: [0.02, 1.0, 0.9], radiance: 3.5}
