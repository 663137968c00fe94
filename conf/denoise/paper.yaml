# paper profile of the denoise stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
