# calibration-room: a floor, a back wall, two side walls at 90 deg to it, and two boxes
# standing on the floor, for plane-angle checks (SegComp style).
# Frames: world y up, the scanner 1.5 m above the floor at the world origin, looking along +z and
# tilted down 8 deg (rpy_deg[0] > 0 tilts the view down), so the floor fills about the lower
# third of the image.
# Known angles between planes (SegComp measure, folded into [0, 90] deg):
#   floor (1) / every wall (2, 3, 4): 90;  back wall (2) / side walls (3, 4): 90;  side wall 3 / 4: 0
#   box 10 (yaw 30 deg): faces 14, 15 (+-z) at 30 deg and faces 10, 11 (+-x) at 60 deg to the back wall;
#                        top face 12 parallel to the floor (0 deg), every side face at 90 deg to it
#   box 20 (yaw 45 deg): faces 20, 21, 24, 25 at 45 deg to the back wall; top face 22 parallel to the floor
#   box 10 face 14 / box 20 face 25: 15 deg
name: calibration-room
sensor:
  position_m: [0, 0, 0]
  rpy_deg: [8, 0, 0]
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, -1.5, 0], normal: [0, 1, 0]}    # floor
  - {type: plane, id: 2, reflectance: 0.6, point_m: [0, 0, 5.6], normal: [0, 0, -1]}     # back wall
  - {type: plane, id: 3, reflectance: 0.55, point_m: [-2.3, 0, 0], normal: [1, 0, 0]}    # left wall (-x)
  - {type: plane, id: 4, reflectance: 0.55, point_m: [2.3, 0, 0], normal: [-1, 0, 0]}    # right wall (+x)
  - {type: box, id: 10, reflectance: 0.7, center_m: [-0.85, -1.2, 3.6], size_m: [0.8, 0.6, 0.8], rpy_deg: [0, 30, 0]}
  - {type: box, id: 20, reflectance: 0.65, center_m: [0.95, -1.225, 4.3], size_m: [0.85, 0.55, 0.85], rpy_deg: [0, 45, 0]}
