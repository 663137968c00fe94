# smoke profile of the evaluate stage: no figures, and no SVR (not trained in smoke)
defaults:
  - default
  - _self_
figures: false
methods: [dbo-dtcn, dtcn, persistence, arx, rf, mechanistic]
