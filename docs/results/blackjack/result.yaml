name: blackjack
env: blackjack
budget: evolve 3 GP seeds x 24 programs x 6 generations (halving) x 4 seeds x 100k
  frames x 200 evaluation hands; comparison 10 seeds x 100k frames x 1000 hands
paper_budget: evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison
  50 seeds x 1M frames
bounds:
- -1
- 1
gp_seeds:
- 0
- 1
- 2
evolve:
- experiment=quick
- gp.pop=24
- gp.generations=6
- evaluator.batch=12
- gp.fidelity.kind=halving
- fitness.seeds=4
- algo.eval_episodes=200
- algo.frames=100000
evolved: best
compare:
  overrides:
  - seeds=10
  - eval_episodes=1000
  - algo.frames=100000
  rewards:
  - original
  - lisr
  - eorp
  - relara
  - rosa
command: python recipes/reproduce.py result=blackjack
