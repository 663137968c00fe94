# smoke profile of the evaluate stage: no figures, and no SVR (not trained in smoke)
defaults:
  - default
  - _self_
figures: false
methods: [dbo-dtcn, dtcn, hybrid, subnet, sindy, persistence, arx, rf, mechanistic]
