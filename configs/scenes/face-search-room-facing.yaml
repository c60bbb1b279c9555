# Issue 13: face-search-room's search mission (thesis 4.1) by the same bare-headed subject, observed by a camera
# that sees the face. face-search-room's camera sees the subject only from behind, and from behind a head's pitch is
# not observable; a lab with a markerless participant puts the camera where it faces them. It cannot stay where
# face-search-room has it: there the bottles stand at the walls, and no camera that sees all four also faces the
# subject while they look at them (scripts/face_search_camera_bound.py: the best leaves the face 97° from it). So the same room (size, window, lights), the same four green bottles (one of them
# hidden) and the same subject; the camera is on the window wall, high, looking back and down over the furniture
# at where the subject walks, and the furniture stands between them:
# - bottle_1 on a 1.45 m cabinet, bottle_2 on a bench, bottle_3 on a table: 2.0-2.3 m from the camera, within 55 deg
#   of the subject's face during every dwell, the subject 2.5-3.9 m from the camera (face 30-45 px tall);
# - bottle_hidden on a table behind the cabinet and a partition: in the camera's view, never in the subject's sight.
# The subject comes in far from the camera and does not turn their back on it while searching (from behind, pitch
# is lost again); after a second look at the first find they walk out of the camera's view, sideways.
name: face-search-room-facing
description: "face-search-room with the camera facing the subject: walk-and-look search for green bottles, the face in view (markerless tracking)."
camera:
  position: [4.85, 2.3, 2.0]
  look_at: [2.2, 2.3, 0.9]
room:
  size: [5.0, 4.6, 2.8]
sensor:
  iris: {enabled: true}
  range: {max_range: 6.0}
furniture:
  - {name: cabinet, kind: box, position: [3.0, 3.05, 0.0], size: [0.3, 0.9, 1.45]}
  - {name: partition, kind: box, position: [3.4, 2.675, 0.0], size: [0.5, 0.15, 1.45]}
  - {name: table_c, kind: table, position: [3.4, 3.1, 0.0], size: [0.5, 0.6, 0.75]}  # behind the cabinet and partition
  - {name: bench, kind: bench, position: [3.05, 2.2, 0.0], yaw_deg: 90, size: [0.7, 0.35, 0.45]}
  - {name: table_b, kind: table, position: [3.35, 1.55, 0.0], size: [0.6, 0.6, 0.75]}
  - {name: chair, kind: chair, position: [1.1, 0.9, 0.0], yaw_deg: 45, size: [0.45, 0.45, 0.9]}
objects:
  - {name: bottle_1, cls: green_bottle, position: [3.0, 3.1, 1.45]}
  - {name: bottle_2, cls: green_bottle, position: [3.05, 2.15, 0.45]}
  - {name: bottle_3, cls: green_bottle, position: [3.3, 1.6, 0.75]}
  - {name: bottle_hidden, cls: green_bottle, position: [3.4, 3.1, 0.75]}
subject:
  head: face
  face: {texture: obama, scale: [1.02, 1.05, 1.07]}  # as face-search-room
  head_height: 1.65
trajectory:
  kind: search
  duration: 30.0
  position: [1.2, 3.6]
  yaw_deg: -15.0
  walk_speed: 0.6
  transition: 1.0
  waypoints:
    - {position: [1.8, 3.0], look_at: bottle_1, dwell: 3.0}
    - {position: [1.8, 3.0], look_at: bottle_2, dwell: 3.0}  # a turn of the head, no walk
    - {position: [2.4, 2.3], look_at: bottle_3, dwell: 3.0}  # the walk there keeps the face towards the camera
    - {position: [2.4, 2.3], look_at: bottle_1, dwell: 3.0}  # a second look at the first find
    - {position: [2.4, 0.5]}  # out of the camera's view, past the partition that hides bottle_hidden
  wobble_deg: 1.0
ambient: 0.35
lights:
  - {position: [1.8, 2.3, 2.6], intensity: 0.3}
  - {position: [3.8, 2.3, 2.6], intensity: 0.3}
  - {position: [0.8, 2.3, 2.2], intensity: 0.3}
lamps:
  - {name: window, position: [4.99, 2.0, 1.5], size: [0.02, 1.0, 0.9], radiance: 3.5}
