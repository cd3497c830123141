# @package _global_
# Task 'mock' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: mock
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 4096       # algo.frames under experiment=quick
