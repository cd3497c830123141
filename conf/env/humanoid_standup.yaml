# @package _global_
# Task 'humanoid_standup' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: humanoid_standup
  options: {}            # task factory options, e.g. {derived_blocks: true}
  rates:                 # frames/s per worker on the 2-core dev machine, for the evolve's time estimate
    population: 2100     # (bench/README.md: 2 x 8 learners side by side, 2026-12-21 (docs/results/bench_issue16_2026-12-21/eight29.log))
    single: 2100

