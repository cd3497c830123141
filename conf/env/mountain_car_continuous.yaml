# @package _global_
# A task defined in config alone (revolverl.tasks.custom.TaskSpec): gymnasium's MountainCarContinuous-v0,
# which the paper does not use. Its own reward is sparse: +100 on reaching the flag, minus 0.1 * action^2
# every step. The end goal: reach the flag, as fast as possible.
env:
  name: mountain_car_continuous
  options: {}
  task:
    gym_id: MountainCarContinuous-v0
    module: null           # a module to import first (one that registers gym_id); gymnasium's own here
    env_kwargs: {}         # keyword arguments of gym.make
    max_episode_steps: 999 # the time limit (null: the env's registered one)
    observations: [position, velocity]   # the Box observation's values, in order (null: obs_0, obs_1)
    info: []               # info keys exposed as float features
    prev_features: true    # also prev_position, prev_velocity (the state before the step)
    metric:                # the end goal M of an episode
      kind: expression     # expression | success (terminated before the time limit) | original_return
      expression: "1.0"    # one per step, in the reward language (prefix syntax) over the features
      aggregate: sum       # sum | mean | last
      scale: -1.0          # M = -(steps taken): -999 when the flag is never reached, closer to 0 the faster
      description: minus the steps taken to reach the flag (-999 if never)
      low: -999.0          # the range of M (null: unbounded): plots clip their confidence bands to it
      high: 0.0
      unit: steps          # M's unit on the figures' axes (empty: a pure number)
    penalty: "mul(0.1, mul(ctrl_0, ctrl_0))"   # the control cost inside its reward (no_penalty adds it back)
