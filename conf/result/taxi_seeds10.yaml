# @package result
# Claim 10 at the seed level (paper: Sec. VI-D, "p < 10^-4 on all environments"): the program result=taxi
# handed back against the original reward on 10 training seeds each (seeds 500-509; the first 5 are the
# comparison's), where 5 seeds cannot give a p below 2/252 = 0.008. 10 against 10 give 184,756 splits, so an
# exact p < 1e-4 needs a near-complete separation of the two rewards' seeds. After result=taxi (its chosen
# program); the learner, frames and evaluation are its comparison's. python recipes/reproduce.py result=taxi_seeds10
# Budget (ours): 2 rewards x 10 seeds x 200k frames x 100 evaluation episodes. Measured 2026-12-25: 2.4 min (06:06:48-06:09:09), alone.
# Seeds 500-504 retrain to other runs than the taxi result's of 2026-12-17 (4 of 10 trainings bit for bit): its
#   trainings predate 95e1cbc, which changed the networks' float arithmetic (docs/results.md, "Retraining").
# Budget (paper): 50 seeds x 1M frames.
name: taxi_seeds10
env: taxi
evolved_from: taxi
budget: "2 rewards (original, the chosen program of result=taxi) x 10 seeds x 200k frames x 100 episodes"
paper_budget: "comparison 50 seeds x 1M frames"
evolved: best
compare:
  overrides: [seeds=10, eval_episodes=100, algo.frames=200000, algo.compile=false, +learner=pre_parity]
  rewards: [original]
