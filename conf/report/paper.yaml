# paper profile of the report stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
