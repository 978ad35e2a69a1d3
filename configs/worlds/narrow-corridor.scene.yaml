# Two rooms joined by a straight corridor 1.2 m wide, narrower than the camera's standoff
# distance (1.354 m) and than R_blind (1.45 m): from inside it the unknown behind its walls is
# always nearer than the minimum sensing distance, but it is hidden by the walls.
# World frame z up, floor z = 0; the outer wall encloses [0, 10] x [0, 5]; the corridor runs
# from x = 3.5 to x = 6.5 at y in [1.9, 3.1] between two solid blocks.
name: narrow-corridor
objects:
  - {type: plane, id: 1, reflectance: 0.45, point_m: [0, 0, 0], normal: [0, 0, 1]}
  - {type: box, id: 10, reflectance: 0.6, center_m: [5.0, -0.1, 0.75], size_m: [10.4, 0.2, 1.5]}  # south
  - {type: box, id: 16, reflectance: 0.6, center_m: [5.0, 5.1, 0.75], size_m: [10.4, 0.2, 1.5]}   # north
  - {type: box, id: 22, reflectance: 0.6, center_m: [-0.1, 2.5, 0.75], size_m: [0.2, 5.0, 1.5]}   # west
  - {type: box, id: 28, reflectance: 0.6, center_m: [10.1, 2.5, 0.75], size_m: [0.2, 5.0, 1.5]}   # east
  - {type: box, id: 34, reflectance: 0.6, center_m: [5.0, 0.95, 0.75], size_m: [3.0, 1.9, 1.5]}   # block south of the corridor
  - {type: box, id: 40, reflectance: 0.6, center_m: [5.0, 4.05, 0.75], size_m: [3.0, 1.9, 1.5]}   # block north of the corridor
