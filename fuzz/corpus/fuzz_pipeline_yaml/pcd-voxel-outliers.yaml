# PCD (or PLY) cloud -> voxel down-sampling -> statistical outlier removal -> PCD.
#   rangenav run configs/pipelines/pcd-voxel-outliers.yaml cloud.pcd --out out --set voxel.leaf_m=0.02
- type: readers.pcd
  tag: read
- type: filters.voxel
  tag: voxel
  params:
    leaf_m: 0.05
- type: filters.outliers
  tag: outliers
  params:
    mean_k: 8
    stddev_mult: 2.0
- type: writers.pcd
  params:
    filename: "{stem}_clean.pcd"
    encoding: binary_compressed
- type: writers.summary
  params:
    filename: "{stem}_clean.summary.json"
