# smoke profile of the denoise stage: fewer levels and one probe
defaults:
  - default
  - _self_
levels: [1, 2, 3, 4, 5, 6]
probes: 1
