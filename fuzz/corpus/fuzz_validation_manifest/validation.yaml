start_model: perceptron5000-paper
reports: {range: range.json, fov: fov.json, refine: refine.json}
thresholds: {plane_rms_m: 0.004, angle_error_deg: 0.5, target_rms_px: 0.5, range_rms_units: 1.0}
plane_extraction: {distance_threshold_m: 0.012, min_points: 400}
targets: targets/targets.csv
images:
  - file: validation/room.range
    planes:
      - {id: floor, pixel: [470, 256]}
      - {id: back-wall, pixel: [200, 256]}
    angles:
      - {a: floor, b: back-wall, known_deg: 90}
  - {file: validation/other.range, planes: auto}
