# @package result
# BlackJack (paper: Fig. 3, Table II: "the evolved reward achieves higher winning rates").
# python recipes/reproduce.py result=blackjack
# The task is noisy: M is +1/0/-1 per hand (sd ~0.95). The search scores each program on 4 seeds x 200
# evaluation hands (standard error ~0.03), the comparison on 10 seeds x 1000 hands per reward
# (~0.01 per reward; the differences between rewards at this budget are a few hundredths).
# Budget (ours): 3 GP seeds x 24 programs x 6 generations (halving) x 4 seeds x 100k frames; comparison
#   10 seeds x 100k frames x 1000 episodes, 6 rewards; estimated ~50-60 min on the idle 2-core machine.
# Budget (paper): 50 x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: blackjack
env: blackjack
budget: "evolve 3 GP seeds x 24 programs x 6 generations (halving) x 4 seeds x 100k frames x 200 evaluation hands; comparison 10 seeds x 100k frames x 1000 hands"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, select.top_k=0, gp.pop=24, gp.generations=6, evaluator.batch=12, gp.fidelity.kind=halving,
         fitness.seeds=4, algo.eval_episodes=200, algo.frames=100000, algo.compile=false, +learner=pre_parity]
evolved: best
compare:
  overrides: [seeds=10, eval_episodes=1000, algo.frames=100000, algo.compile=false, +learner=pre_parity]
  rewards: [original, lisr, eorp, relara, rosa]
