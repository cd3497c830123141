# @package result
# inverted_pendulum (paper: near-optimal results with near-zero variance (Sec. VI-A), Table II). python recipes/reproduce.py result=inverted_pendulum
# Budget (ours): 3 GP seeds x 16 programs x 4 generations, population jobs (evaluator.batch=16) and
#   successive halving, 1 seed x 30k PPO frames; comparison 5 seeds x 50k frames x 100 evaluation episodes,
#   6 rewards (original, best evolved, LISR, EORP, ReLara, ROSA). Estimated ~60-90 min on the
#   idle 2-core machine (100 evaluation episodes of up to 1000 steps cost about as much as the training).
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: inverted_pendulum
env: inverted_pendulum
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames; comparison 5 seeds x 50k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, select.top_k=0, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false, +learner=pre_parity]
evolved: best
compare:
  overrides: [seeds=5, eval_episodes=100, algo.frames=50000, algo.compile=false, +learner=pre_parity]
  rewards: [original, lisr, eorp, relara, rosa]   # its original reward has no penalty terms: no no_penalty
