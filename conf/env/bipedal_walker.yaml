# @package _global_
# Task 'bipedal_walker' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: bipedal_walker
  options: {}            # task factory options, e.g. {derived_blocks: true}

