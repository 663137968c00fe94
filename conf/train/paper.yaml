# paper profile of the train stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
