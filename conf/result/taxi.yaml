# @package result
# Taxi (paper: Fig. 3 and Table II). python recipes/reproduce.py result=taxi
# Budget (ours): 3 GP seeds x (24 programs x 6 generations, successive halving, 1 seed, 200k PPO frames, as the main job);
#   PPO comparison 5 seeds x 200k frames x 100 evaluation episodes, 7 rewards (original, best evolved,
#   -1.0, LISR, EORP, ReLara, ROSA). Estimated ~50-60 min on the idle 2-core machine. The DQN
#   cross-check (Fig. 7) is result=taxi_dqn, on this result's evolved program.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: taxi
env: taxi
budget: "evolve 3 GP seeds x 24 programs x 6 generations (halving) x 1 seed x 200k frames; PPO comparison 5 seeds x 200k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, select.top_k=0, gp.pop=24, gp.generations=6, evaluator.batch=12, gp.fidelity.kind=halving, algo.frames=200000,
         algo.compile=false, +learner=pre_parity]
evolved: best              # the best program over the GP seeds joins the comparison
labels:
  "expr:-1.0": "-1 per step (the paper's evolved)"
compare:
  overrides: [seeds=5, eval_episodes=100, algo.frames=200000, algo.compile=false, +learner=pre_parity]
  rewards: [original, "expr:-1.0", lisr, eorp, relara, rosa]
