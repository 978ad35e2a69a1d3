# Raw range image -> organized calibrated cloud -> 3-D occupancy (beams from each pixel's exit
# point p_n) -> 2-D grid for the robot's height band -> C-space + NF1 wavefront path -> ROS map,
# safe map, path JSON and summary.
#   rangenav run configs/pipelines/range-occupancy-plan.yaml scan.range --out out \
#       --set plan.goal_m=[3.0,0.0]
# writes out/<stem>.map.yaml + out/<stem>.map.pgm (ROS map_server), out/<stem>.safe.ppm (safe map:
# collision red, physical safe yellow, vision safe green, unknown grey), out/<stem>.path.json and
# out/<stem>.summary.json.
# The pose is the built-in calibration-room's scanner in a z-up world: 1.5 m above the floor at the
# origin, looking along +x and tilted 8 deg down (sensor x -> world y, sensor y -> world z,
# sensor z -> world x: R = Rz(90) Rx(90 + 8)).
- type: readers.range
  tag: read
  params:
    model: perceptron5000-paper
    invalid_value: 0
- type: filters.project
  tag: project
- type: mapping.occupancy
  tag: occupancy
  params:
    position_m: [0, 0, 1.5]
    rpy_deg: [98, 0, 90]
    resolution_m: 0.1
    min_m: [-0.5, -3.0, -0.3]
    max_m: [6.5, 3.0, 2.0]
    z_min_m: 0.1          # floor points (z ~ 0) stay in the floor band below this
    z_max_m: 1.5
    floor_band_m: 0.15
    require_floor: true
- type: planning.plan
  tag: plan
  params:
    start_m: [0.5, 0.0]
    goal_m: [3.0, 0.0]
    robot_radius_m: 0.25
    blind_radius_m: 1.0
    clearance_cap_m: 1.0
    clearance_weight: 0.0
    vision_weight: 0.0
- type: writers.grid
  tag: grid
  params:
    filename: "{stem}.map.yaml"
    safe_map: "{stem}.safe.ppm"
    path: "{stem}.path.json"
- type: writers.summary
  params:
    filename: "{stem}.summary.json"
