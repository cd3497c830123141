# @package _global_
# A small budget for trying things out: the task's quick training budget (env.quick_frames),
# and for evolve a small GP (the paper: gp.pop=50, gp.generations=100, fitness.seeds=10, 1M frames).
algo:
  frames: ${env.quick_frames}
  eval_episodes: 10
gp:
  pop: 8
  generations: 4
fitness:
  seeds: 1
compare_original: true   # evolve: the original reward's fitness beside the best program's (summary.md)
