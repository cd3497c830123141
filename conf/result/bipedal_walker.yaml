# @package result
# bipedal_walker (paper: Fig. 2, Table II; claim 17). python recipes/reproduce.py result=bipedal_walker
# Issue 33: validated selection (select's defaults) and the default learner, comparison on fresh seeds
#   1500-1504 (seed=1), eager (algo.compile=false, so the runs regenerate anywhere).
# M is the paper's end goal: +1 on reaching the end of the terrain, -1 otherwise (a fall or the time limit of
#   1,600 steps). At this budget no policy walks, so every episode scores -1 and M cannot separate the rewards:
#   the verdict rests on the reported hull_distance (the hull's travel along x, read off the Box2D body), tabled
#   beside M with the same seed-level test. The search and its validation still select on M, as the paper does.
# Budget (ours): 3 GP seeds x 16 programs x 4 generations, population jobs (evaluator.batch=16) and successive
#   halving, 1 seed x 30k PPO frames, then validation (4 programs + the original x 3 seeds x 30k); comparison
#   5 seeds x 50k frames x 20 evaluation episodes (of up to 1,600 steps: 100 would cost as much as the trainings),
#   6 rewards (original, the chosen program, LISR, EORP, ReLara, ROSA; the reward has no penalty terms to drop).
#   The gymnasium Box2D env steps one by one in Python. Measured 2026-12-24: 40 min in all (the evolves with
#   their validation 19 min, the comparison 21; tests beside it for about 5), a PPO training of 50k frames
#   with its 20 evaluation episodes 23-30 s, LISR 134-161 s, EORP 179-226 s. No policy reached the end: M was
#   -1 in every episode, every program tied, and the verdict rests on hull_distance (docs/results.md, claim 17).
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: bipedal_walker
env: bipedal_walker
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 30k; comparison seeds 1500-1504 x 50k frames x 20 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false]
evolved: best
compare:
  overrides: [seed=1, seeds=5, eval_episodes=20, algo.frames=50000, algo.compile=false]
  rewards: [original, lisr, eorp, relara, rosa]
