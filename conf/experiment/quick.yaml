# @package _global_
# A small budget per task (env.quick_frames) for trying things out; the paper's budget is algo.frames=1000000.
algo:
  frames: ${env.quick_frames}
  eval_episodes: 10
