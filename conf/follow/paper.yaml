# paper profile of the follow stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
