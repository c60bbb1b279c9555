# Issue 13, bad input: two faces, one of them not a head. The bare-headed subject faces the camera
# 1.2 m away and turns his head (yaw +-45 deg, pitch +-15 deg); behind him, on the back wall 2.4 m from
# the camera, hangs a poster of another face (a flat picture: a face for the eye, a plane for depth).
# A markerless tracker takes the nearest face on a cold start and rejects the flat one.
name: face-poster
description: "Bare-headed subject 1.2 m away with a face poster on the wall behind (two faces; one is flat)."
camera:
  position: [0.6, 2.5, 1.55]
  look_at: [1.8, 2.6, 1.55]
room:
  size: [3.0, 5.0, 2.8]
furniture:
  - {name: shelf, kind: shelf, position: [2.75, 1.2, 0.0], yaw_deg: 90, size: [1.0, 0.4, 1.6]}
posters:
  - {name: poster, image: biden, position: [2.99, 3.15, 1.6], yaw_deg: 180.0, size: [0.4, 0.4]}
subject:
  head: face
  face: {texture: obama, scale: [1.02, 1.05, 1.07]}  # not the canonical face: a little deeper, wider and longer
  head_height: 1.62
  body: {skin_color: [200, 145, 120], shirt_color: [60, 70, 95]}
trajectory:
  kind: yaw_pitch_sweep
  duration: 22.0
  position: [1.8, 2.5]
  yaw_deg: 180.0
  amplitude_deg: 45.0
  period: 8.0
  pitch_amplitude_deg: 15.0
  pitch_period: 11.0
  wobble_deg: 0.8
ambient: 0.35
lights:
  - {position: [1.0, 2.5, 2.6], intensity: 0.35}
  - {position: [0.8, 1.5, 2.0], intensity: 0.3}
  - {position: [0.8, 3.5, 2.0], intensity: 0.3}
