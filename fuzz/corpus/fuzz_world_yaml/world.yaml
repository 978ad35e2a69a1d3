name: room
world: room.scene.yaml
start_m: [0.5, 0.5]
goal_m: [2.5, 2.5]
start_yaw_deg: 45
map_cell_m: 0.25
wall_height_m: 1.5
description: a room
