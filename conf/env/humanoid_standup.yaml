# @package _global_
# Task 'humanoid_standup' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: humanoid_standup
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 100000       # algo.frames under experiment=quick

