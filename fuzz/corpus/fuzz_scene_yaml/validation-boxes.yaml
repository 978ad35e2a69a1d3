# validation-boxes: three boxes at known angles (yaw 20, 40 and 70 deg) on a floor in front of a
# wall, scanner 1.2 m above the floor, tilted down 10 deg. Frames as in calibration-room. The
# second validation scene of `simulate-calibration`.
name: validation-boxes
sensor:
  position_m: [0, 0, 0]
  rpy_deg: [10, 0, 0]
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, -1.2, 0], normal: [0, 1, 0]}
  - {type: plane, id: 2, reflectance: 0.6, point_m: [0, 0, 5.0], normal: [0, 0, -1]}
  - {type: box, id: 10, reflectance: 0.7, center_m: [-1.0, -0.85, 3.2], size_m: [0.7, 0.7, 0.7], rpy_deg: [0, 20, 0]}
  - {type: box, id: 20, reflectance: 0.7, center_m: [0.1, -0.9, 3.6], size_m: [0.8, 0.6, 0.5], rpy_deg: [0, 40, 0]}
  - {type: box, id: 30, reflectance: 0.7, center_m: [1.2, -0.8, 3.0], size_m: [0.6, 0.8, 0.6], rpy_deg: [0, 70, 0]}
