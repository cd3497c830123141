# @package _global_
# Task 'inverted_pendulum' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: inverted_pendulum
  options: {}            # task factory options, e.g. {derived_blocks: true}
  quick_frames: 100000       # algo.frames under experiment=quick

