# paper profile of the plan stage: the paper's scaling (10 m horizontal, 5 m vertical voxels)
defaults:
  - default
  - _self_
synthetic:
  resolution: [10.0, 10.0, 5.0]
  shape: [100, 100, 24]
  shelf_depth: 25.0
  trench_depth: 110.0
  trench_width: 140.0
