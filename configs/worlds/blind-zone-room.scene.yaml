# A room [0, 8] x [0, 6] split by a tall partition (x = 4, y from 0 to 4.2) with low boxes
# (0.25 m, below the camera's view once they are nearer than R_blind) just around the
# partition's end, where a robot turning the corner has never seen them.
# World frame z up, floor z = 0.
name: blind-zone-room
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, 0, 0], normal: [0, 0, 1]}
  - {type: box, id: 10, reflectance: 0.6, center_m: [4.0, -0.1, 0.75], size_m: [8.4, 0.2, 1.5]}   # south
  - {type: box, id: 16, reflectance: 0.6, center_m: [4.0, 6.1, 0.75], size_m: [8.4, 0.2, 1.5]}    # north
  - {type: box, id: 22, reflectance: 0.6, center_m: [-0.1, 3.0, 0.75], size_m: [0.2, 6.0, 1.5]}   # west
  - {type: box, id: 28, reflectance: 0.6, center_m: [8.1, 3.0, 0.75], size_m: [0.2, 6.0, 1.5]}    # east
  - {type: box, id: 34, reflectance: 0.6, center_m: [4.0, 2.1, 0.75], size_m: [0.2, 4.2, 1.5]}    # partition
  - {type: box, id: 40, reflectance: 0.7, center_m: [4.9, 3.6, 0.125], size_m: [0.6, 0.5, 0.25]}  # low box behind the partition end
  - {type: box, id: 46, reflectance: 0.7, center_m: [5.6, 2.4, 0.125], size_m: [0.5, 0.6, 0.25]}  # low box further down
  - {type: box, id: 52, reflectance: 0.7, center_m: [2.6, 4.9, 0.15], size_m: [0.5, 0.5, 0.3]}   # low box near the gap
