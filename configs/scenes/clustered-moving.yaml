# Thesis 4.3: six objects of three categories (tools: drill, screwdriver; toys: red ball, paddle;
# cups: green cup, orange-and-white cup) 20 cm apart on a table; the subject, across the table from the
# camera, looks at each in turn for a few seconds.
# The moving-camera twin of clustered.yaml (same room, table, objects and subject): the observing robot drives
# slowly (3 cm/s) along the near side of the table, its camera turning to keep the table centre in view, so the
# same objects are seen from 25 degrees to the right to 25 degrees to the left. Compare its figures with
# clustered's to see what a moving camera costs.
name: clustered-moving
description: "Clustered OOIs (thesis 4.3) seen by a robot driving slowly past the table."
camera:
  position: [0.5, 2.5, 1.35]
  look_at: [1.9, 2.5, 0.95]
  path:
    - {t: 0.0, position: [0.5, 1.9, 1.35]}
    - {t: 40.0, position: [0.5, 3.1, 1.35]}
room:
  size: [4.5, 5.0, 2.8]
furniture:
  - {name: table, kind: table, position: [1.6, 2.5, 0.0], size: [0.8, 1.2, 0.75]}
objects:
  - {name: drill, cls: drill, position: [1.5, 2.3, 0.75], yaw_deg: 90}
  - {name: screwdriver, cls: screwdriver, position: [1.7, 2.3, 0.75], yaw_deg: 90}
  - {name: red_ball, cls: red_ball, position: [1.5, 2.5, 0.75]}
  - {name: paddle, cls: paddle, position: [1.7, 2.5, 0.75], yaw_deg: 90}
  - {name: green_cup, cls: green_cup, position: [1.5, 2.7, 0.75]}
  - {name: orange_white_cup, cls: orange_white_cup, position: [1.7, 2.7, 0.75]}
subject:
  head_height: 1.3
trajectory:
  kind: look_targets
  duration: 40.0
  position: [2.35, 2.5]
  targets: [drill, red_ball, green_cup, screwdriver, paddle, orange_white_cup]
  dwell: 4.0
  transition: 1.0
  wobble_deg: 0.6
ambient: 0.35
lights:
  - {position: [1.6, 2.5, 2.6], intensity: 0.4}
  - {position: [3.0, 1.5, 2.6], intensity: 0.3}
  - {position: [0.6, 3.0, 2.0], intensity: 0.25}
