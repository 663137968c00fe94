# smoke profile of the plan stage: the default (already a few seconds) without the 3D figure
defaults:
  - default
  - _self_
figures_3d: false
