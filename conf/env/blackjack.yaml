# @package _global_
# Task 'blackjack' (revolverl.tasks). Features, metric and original reward: revolverl/tasks/.
env:
  name: blackjack
  options:
    native: true         # the native torch simulator (revolverl.envs.simulators.native); false: gymnasium envs
