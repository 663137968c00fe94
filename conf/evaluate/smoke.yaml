# smoke profile of the evaluate stage: the default with smaller/larger budgets
defaults:
  - default
  - _self_
figures: false
# free-running SVR/RF cost ~6 scikit-learn calls per step: left out of the smoke budget
methods: [dbo-dtcn, dtcn, persistence, arx, mechanistic]
