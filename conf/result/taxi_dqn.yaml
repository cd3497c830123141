# @package result
# The Taxi DQN cross-check (paper: Fig. 7; Sec. VI-D: DQN learns with the original reward but is not
# near-optimal within 2M steps, -1 is near-optimal within 500k). python recipes/reproduce.py result=taxi_dqn
# after result=taxi (its best evolved program is compared here). One figure: a PPO and a DQN panel.
# Budget (ours): on original, the best evolved and -1.0, 5 seeds x 100 evaluation episodes each:
#   PPO 200k frames; our DQN with SB3's settings 200k frames; SB3's own DQN (through
#   EvolvedRewardWrapper) 100k frames. Estimated ~2h on the idle 2-core machine (SB3's DQN through
#   the wrapper: 6.4 ms a wrapper step measured under load 6.5, raw Taxi 0.22 ms; ~1h of the 2h);
#   extra.sb3_dqn.frames=50000 halves its part.
# Budget (paper): 2M DQN steps (seeds not given).
name: taxi_dqn
env: taxi
evolved_from: taxi         # the evolved program: docs/results/taxi/evolve/seed*/best_reward.json
budget: "5 seeds x 100 episodes per reward; PPO 200k frames; our DQN (SB3's settings) 200k frames; SB3 DQN 100k frames"
paper_budget: "DQN 2M steps"
evolved: best
labels:
  "expr:-1.0": "-1 per step (the paper's evolved)"
compare:
  overrides: [seeds=5, eval_episodes=100, algo.frames=200000, algo.compile=false, +learner=pre_parity]
  rewards: [original, "expr:-1.0"]
dqn:                       # our DQN with SB3's settings (they live in conf/algo/dqn_sb3.yaml)
  overrides: [algo=dqn_sb3, seeds=5, eval_episodes=100, algo.frames=200000]
  rewards: [original, "expr:-1.0"]
sb3_dqn:                   # stable-baselines3's DQN through EvolvedRewardWrapper (conf/algo/sb3_dqn.yaml)
  overrides: [algo=sb3_dqn, seeds=5, eval_episodes=100, algo.frames=100000]
  rewards: [original, "expr:-1.0"]
