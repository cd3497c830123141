# @package result
# Humanoid with validation at the comparison's budget (issue 31's validated selection; what docs/results.md's
# Humanoid row said to try). The humanoid result's validation trained 30k frames, where its chosen program was
# +0.34 m ahead of the original on 3 of 3 seeds, and its comparison 50k, where the program was worse on 5 of 5
# fresh seeds (0.42 against 0.64 m, p = 0.024): at 30k the original reward had barely started. Here the search
# is the humanoid result's (the same seeds and config: its trainings are the same), validation trains
# select.frames=50000, and the chosen program meets the original on the same fresh seeds 1500-1504.
# python recipes/reproduce.py result=humanoid_select50k
# Budget (ours): evolve as result=humanoid, validation 4 programs + original x 3 seeds x 50k; comparison 2 rewards
#   (original, the chosen program) x 5 seeds x 50k frames x 100 episodes. About 30 min measured (2026-12-25: the
#   evolves with their validation about 9 min each, validation 2.8-3.6 min of them; the comparison 3.0 min, alone).
# Measured: validation judged every GP seed's choice a tie; the one handed back, healthy_reward - qz_torso, went
#   0.27 against the original's 0.64 m on the fresh seeds (p = 0.024, 0 of 5): worse, as humanoid's choice was.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: humanoid_select50k
env: humanoid
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 50k; comparison 2 rewards x seeds 1500-1504 x 50k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false, select.frames=50000]
evolved: best
compare:
  overrides: [seed=1, seeds=5, eval_episodes=100, algo.frames=50000, algo.compile=false]
  rewards: [original]
