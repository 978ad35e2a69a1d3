# The paper's corner (Figs. 4-8), world frame z up, floor at z = 0: a corridor 2.0 m wide runs
# north from y = 0 to y = 6 and turns east at its top (y in [4.4, 6.0]) to x = 7. The inner
# corner (2.0, 4.4) hides the east leg until the robot is close to it, i.e. until the unknown
# territory around the turn lies within R_blind (1.46 m for configs/robots/hermies.yaml).
# Walls 0.2 m thick, 1.5 m high. Box ids step by 6 (a box labels 6 faces).
name: corner
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, 0, 0], normal: [0, 0, 1]}
  - {type: box, id: 10, reflectance: 0.6, center_m: [-0.1, 3.0, 0.75], size_m: [0.2, 6.4, 1.5]}   # west wall
  - {type: box, id: 16, reflectance: 0.6, center_m: [3.5, 6.1, 0.75], size_m: [7.4, 0.2, 1.5]}    # north wall
  - {type: box, id: 22, reflectance: 0.6, center_m: [1.1, -0.1, 0.75], size_m: [2.4, 0.2, 1.5]}   # south end
  - {type: box, id: 28, reflectance: 0.6, center_m: [2.1, 2.15, 0.75], size_m: [0.2, 4.5, 1.5]}   # inner wall, vertical leg
  - {type: box, id: 34, reflectance: 0.6, center_m: [4.6, 4.3, 0.75], size_m: [5.2, 0.2, 1.5]}    # inner wall, east leg
  - {type: box, id: 40, reflectance: 0.6, center_m: [7.1, 5.2, 0.75], size_m: [0.2, 1.8, 1.5]}    # east end
