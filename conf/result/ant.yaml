# @package result
# ant (paper: Fig. 2, Table II); 1h43 measured, over the hour: the comparison alone is 63 min. python recipes/reproduce.py result=ant
# Budget (ours): 3 GP seeds x 16 programs x 4 generations, population jobs (evaluator.batch=16) and
#   successive halving, 1 seed x 30k PPO frames; comparison 5 seeds x 50k frames x 100 evaluation episodes,
#   7 rewards (original, no_penalty, best evolved, LISR, EORP, ReLara, ROSA). Measured 2026-12-21 on the
#   2-core machine: the evolves 40 min, the comparison 63 min (LISR and EORP 3-4 min a training).
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: ant
env: ant
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames; comparison 5 seeds x 50k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
bounds: null
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, select.top_k=0, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false, +learner=pre_parity]
evolved: best
compare:
  overrides: [seeds=5, eval_episodes=100, algo.frames=50000, algo.compile=false, +learner=pre_parity]
  rewards: [original, no_penalty, lisr, eorp, relara, rosa]
