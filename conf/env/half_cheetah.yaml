# @package _global_
# Task 'half_cheetah' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: half_cheetah
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 100000       # algo.frames under experiment=quick

