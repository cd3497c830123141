# @package result
# The Taxi DQN claim at its own budget (paper: Sec. VI-D, "-1 is near-optimal within 500k steps"): our DQN
# with SB3's settings (as result=taxi_dqn's dqn stage) at 500k frames, on `-1.0` alone (the claim is about
# it; taxi_dqn has the original and the evolved reward beside it at 200k). python recipes/reproduce.py result=taxi_dqn_500k
# Budget (ours): 6 seeds x 500k frames x 100 evaluation episodes (6, not 5: on 2 workers the sixth fills the
#   third round for free); ~14 CPU-min per training (taxi_dqn's 5.4 per 200k), ~42 min on the idle 2-core machine.
# Budget (paper): 500k DQN steps (seeds not given).
name: taxi_dqn_500k
env: taxi
budget: "our DQN (SB3's settings) 6 seeds x 500k frames x 100 episodes, -1.0 only"
paper_budget: "DQN 500k steps"
labels:
  "expr:-1.0": "-1 per step (the paper's evolved)"
dqn:
  overrides: [algo=dqn_sb3, seeds=6, eval_episodes=100, algo.frames=500000]
  rewards: ["expr:-1.0"]
