# Low obstacles that only the blind zone hides: they lie just around the partition's end.
name: blind-zone-room
description: room with a partition and low boxes hidden behind its end until they are in the blind zone
world: blind-zone-room.scene.yaml
start_m: [2.0, 1.0]
start_yaw_deg: 90
goal_m: [6.0, 1.0]
