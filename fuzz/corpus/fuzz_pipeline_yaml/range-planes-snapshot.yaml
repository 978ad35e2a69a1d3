# Raw range image -> 7x7 median -> organized calibrated cloud -> planes -> summary + snapshots.
#   rangenav run configs/pipelines/range-planes-snapshot.yaml scan.range --out out
# writes out/<stem>.summary.json, out/<stem>.planes.png (planes coloured by label) and
# out/<stem>.residual.png (each plane point coloured by its distance to its plane). Headless: the
# snapshot writer starts its own Xvfb when DISPLAY is unset.
- type: readers.range
  params:
    model: perceptron5000-paper
- type: filters.median
  params:
    k: 7
- type: filters.project
- type: filters.planes
  tag: planes
  params:
    min_points: 1500
- type: writers.summary
  params:
    filename: "{stem}.summary.json"
- type: writers.snapshot
  tag: labels
  inputs: planes
  params:
    filename: "{stem}.planes.png"
    color: label
    view: sensor
    width: 800
    height: 600
    title: planes by label
- type: writers.snapshot
  tag: residuals
  inputs: planes
  params:
    filename: "{stem}.residual.png"
    color: residual
    view: front
    width: 800
    height: 600
