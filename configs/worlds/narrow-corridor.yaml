# A corridor narrower than the standoff distance (conservative planners cannot enter it).
name: narrow-corridor
description: two rooms joined by a 1.2 m corridor, narrower than the standoff distance and R_blind
world: narrow-corridor.scene.yaml
start_m: [1.5, 2.5]
start_yaw_deg: 0
goal_m: [8.5, 2.5]
