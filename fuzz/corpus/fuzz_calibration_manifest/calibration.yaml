model: perceptron5000-paper
images:
  - {file: planes/plane_01_a.pcd, z_m: 1.60}
  - {file: planes/plane_02_a.pcd, z_m: 2.10}
  - {file: planes/plane_03_a.pcd, z_m: 2.60}
targets: targets/targets.csv
window_px: 7
pixel_sigma_px: 0.1
survey_sigma_m: 0.001
range_sigma_m: 0.002
plane_distance_sigma_m: 0.001
samples_per_plane: 300
hold: [h1, theta]
range_report: range.json
