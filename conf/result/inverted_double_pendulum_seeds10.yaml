# @package result
# Claim 10 at the seed level (paper: Sec. VI-D, "p < 10^-4 on all environments"): the program result=inverted_double_pendulum
# handed back against the original reward on 10 training seeds each (seeds 1500-1509; the first 5 are the
# comparison's), where 5 seeds cannot give a p below 2/252 = 0.008. 10 against 10 give 184,756 splits, so an
# exact p < 1e-4 needs a near-complete separation of the two rewards' seeds. After result=inverted_double_pendulum (its chosen
# program); the learner, frames and evaluation are its comparison's. python recipes/reproduce.py result=inverted_double_pendulum_seeds10
# Budget (ours): 2 rewards x 10 seeds x 50k frames x 100 evaluation episodes. Measured 2026-12-25: 3.7 min (06:15:19-06:19:01), alone.
# Budget (paper): 50 seeds x 1M frames.
name: inverted_double_pendulum_seeds10
env: inverted_double_pendulum
evolved_from: inverted_double_pendulum
budget: "2 rewards (original, the chosen program of result=inverted_double_pendulum) x 10 seeds x 50k frames x 100 episodes"
paper_budget: "comparison 50 seeds x 1M frames"
evolved: best
compare:
  overrides: [seed=1, seeds=10, eval_episodes=100, algo.frames=50000, algo.compile=false]
  rewards: [original]
