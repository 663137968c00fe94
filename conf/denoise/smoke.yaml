# smoke profile of the denoise stage: fewer levels
defaults:
  - default
  - _self_
levels: [1, 2, 3, 4, 5, 6]
