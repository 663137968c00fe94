# smoke profile of the tune stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
