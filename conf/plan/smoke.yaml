# smoke profile of the plan stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
