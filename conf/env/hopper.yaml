# @package _global_
# Task 'hopper' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: hopper
  options:              # task factory options, e.g. derived_blocks: true
    batched_physics: true  # step the sub-envs' MuJoCo physics in batch (revolverl.envs.simulators.mujoco; same values)
    physics_threads: 0     # its threads (0: the usable cores, at most 8; 1 in a processes-backend worker)
  rates:                 # frames/s per worker on the 2-core dev machine, for the evolve's time estimate
    population: 6700     # (bench/README.md: 2 x 8 learners side by side, 2026-12-21 (docs/results/bench_issue16_2026-12-21/eight29.log))
    single: 3300

