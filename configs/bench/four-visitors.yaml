# A benchmark scene, not one of the shipped scenes (issue 24's speed row "4 people >= 30 fps"): four bare-headed
# visitors side by side 1.5-1.9 m from the camera, every head wholly in view, each looking about at their own pace
# (yaw +-30 deg, pitch +-10 deg). Faces: the two baked photos (static/sim/face/) shared two and two, told apart by
# hair, face scale, height, skin and shirt. `hpt4m --config C bench synthetic:configs/bench/four-visitors.yaml`.
name: four-visitors
description: "Four visitors side by side at 1.5-1.9 m, all in view: the tracker's four-person speed."
camera:
  position: [0.3, 2.5, 1.45]
  look_at: [2.5, 2.5, 1.45]
room:
  size: [4.0, 5.0, 2.8]
sensor:
  range: {max_range: 6.0}
furniture:
  - {name: shelf, kind: shelf, position: [3.75, 3.6, 0.0], yaw_deg: 90, size: [1.0, 0.4, 1.6]}
subjects:
  - name: ana
    head: face
    face: {texture: obama, hair_color: [38, 32, 30], scale: [1.02, 1.05, 1.07]}
    head_height: 1.64
    body: {shirt_color: [60, 75, 120], trousers_color: [50, 50, 58], skin_color: [152, 97, 83]}
    trajectory: {kind: yaw_pitch_sweep, duration: 20.0, position: [1.85, 1.85], yaw_deg: 190.0, amplitude_deg: 30.0,
                 period: 7.0, pitch_amplitude_deg: 10.0, pitch_period: 10.0, wobble_deg: 0.8, seed: 7}
  - name: ben
    head: face
    face: {texture: biden, hair_color: [185, 182, 175], scale: [1.0, 0.97, 1.0]}
    head_height: 1.72
    body: {shirt_color: [140, 60, 45], trousers_color: [80, 70, 55], skin_color: [221, 164, 138]}
    trajectory: {kind: yaw_pitch_sweep, duration: 20.0, position: [1.6, 2.3], yaw_deg: 182.0, amplitude_deg: 30.0,
                 period: 9.0, pitch_amplitude_deg: 10.0, pitch_period: 13.0, wobble_deg: 0.8, seed: 11}
  - name: cat
    head: face
    face: {texture: obama, hair_color: [120, 75, 40], scale: [0.96, 0.95, 1.0]}
    head_height: 1.58
    body: {shirt_color: [70, 130, 80], trousers_color: [40, 40, 45], skin_color: [152, 97, 83]}
    trajectory: {kind: yaw_pitch_sweep, duration: 20.0, position: [1.6, 2.75], yaw_deg: 178.0, amplitude_deg: 30.0,
                 period: 11.0, pitch_amplitude_deg: 10.0, pitch_period: 8.0, wobble_deg: 0.8, seed: 13}
  - name: dev
    head: face
    face: {texture: biden, hair_color: [60, 45, 35], scale: [1.04, 1.06, 1.04]}
    head_height: 1.80
    body: {shirt_color: [120, 110, 60], trousers_color: [60, 60, 70], skin_color: [221, 164, 138]}
    trajectory: {kind: yaw_pitch_sweep, duration: 20.0, position: [1.85, 3.2], yaw_deg: 170.0, amplitude_deg: 30.0,
                 period: 8.0, pitch_amplitude_deg: 10.0, pitch_period: 12.0, wobble_deg: 0.8, seed: 17}
ambient: 0.35
lights:
  - {position: [1.0, 2.5, 2.6], intensity: 0.35}
  - {position: [0.8, 1.5, 2.0], intensity: 0.3}
  - {position: [0.8, 3.5, 2.0], intensity: 0.3}
  - {position: [3.0, 2.5, 2.6], intensity: 0.25}
