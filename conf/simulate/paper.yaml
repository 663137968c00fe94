# paper profile of the simulate stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
