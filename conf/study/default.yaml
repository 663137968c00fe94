# @package _global_
# The full default study on 2 CPU cores (reduced budgets); target 30 minutes, measured times in
# benchmarks/README.md.
study:
  profile: default
