# smoke profile of the evaluate stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
figures: false
