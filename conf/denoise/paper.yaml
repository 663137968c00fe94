# paper profile of the denoise stage: the paper's bases and levels (the default), more probes
defaults:
  - default
  - _self_
probes: 4
