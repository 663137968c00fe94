# paper profile of the denoise stage: the paper's bases and levels (the default)
defaults:
  - default
  - _self_
