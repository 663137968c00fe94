# paper profile of the importer stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
