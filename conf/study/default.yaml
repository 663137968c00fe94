# @package _global_
# The full default study on 2 CPU cores (reduced budgets), at most 30 minutes.
study:
  profile: default
