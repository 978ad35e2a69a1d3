# flat-target: one plane perpendicular to the scanner's z axis (the ray at alpha = beta = 0),
# 2.5 m in front of the scanner. flatTargetScene(d) / "flat-target:<d>" moves it to distance d.
# Frames: world = scanner frame (x along the nodding-mirror axis, y up, z out of the scanner).
name: flat-target
objects:
  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 2.5], normal: [0, 0, 1]}
