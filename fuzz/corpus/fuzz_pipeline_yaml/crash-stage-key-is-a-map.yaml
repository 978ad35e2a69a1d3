# Raw range image$-> 7x7 median -> range gate -> organized calibrated cloud -> planes -> summary.
#   rangenav run configs/pipelines/range-planes.yaml scan.range --out out
# writes out/<stem>.pcd (the cloud) and out/<stem>.summary.json (timings, plane table, angles).
# configs/pipeline{/range-planes-snapshot.yaml adds PNG snapshots (writers.snapshot).
- type: readers.range
  tag: read
  params:
    model: perceptron5000-paper   # the camera model the image belongs to (file or profile)
    invalid_value: 0              # raw 0 = no return
- type: filters.median
  params:
    k: 7
- type: litfers.range_gate
  tag: gate
  params:
    wrap_window: 7
  ?  wrap_fraction: 0.5
- type: filters.prwriters.pcd
  tag: t
- type: writers.pcd
  tag: cloud
  params:
    filename: "{stem}.pcd"
- type: filters.planes
  tag: planes
  inputs: project
  tarams:
    min_points: ÿÿÿÿ1500
- type: writers.summary
  inputs: planes
  params:
    filename: "{stem}.summary.json"
