# The paper's corner scenario (Figs. 4-8): drive north up the corridor and round the corner east.
name: corner
description: corridor turning a corner whose far side lies in the blind zone when it comes into view
world: corner.scene.yaml
start_m: [1.0, 0.9]
start_yaw_deg: 90
goal_m: [6.3, 5.2]
