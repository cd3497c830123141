# @package _global_
# Our own env, described in this file alone: docs/examples/point_goal/point_goal_env.py registers
# PointGoal-v0 (sparse: +1 on reaching x >= 1, else 0). The end goal: reach it in as few steps as possible.
env:
  name: point_goal
  quick_frames: 30000
  task:
    gym_id: PointGoal-v0
    module: point_goal_env     # imported first (it registers the env): run with PYTHONPATH=docs/examples/point_goal
    max_episode_steps: 50
    observations: [x, v]
    info: [distance]
    prev_features: true
    metric:
      kind: expression
      expression: "1.0"        # one per step
      aggregate: sum
      scale: -1.0              # M = -(steps taken): -50 when the goal is never reached
      description: minus the steps taken to reach x >= 1 (-50 if never)
      low: -50.0
      high: 0.0
      unit: steps              # on the figures' axes
