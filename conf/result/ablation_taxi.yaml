# @package result
# The F_train ablation on Taxi (paper: Fig. 4, "20-30% fewer generations with F_train", run there on Ant
# and Humanoid). python recipes/reproduce.py result=ablation_taxi
# Budget (ours): fitness.mode=total and post, 5 GP seeds each, 16 programs x 6 generations (halving),
#   1 seed, 200k PPO frames (the main job's: at 100k the best programs' F_post is mostly 0); ~50-60 min.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames per mode, on Ant and Humanoid.
name: ablation_taxi
env: taxi
budget: "2 modes x 5 GP seeds x 16 programs x 6 generations (halving) x 1 seed x 200k frames"
paper_budget: "2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant, Humanoid)"
ablation:
  modes: [total, post]
  gp_seeds: [0, 1, 2, 3, 4]
  level: 100               # F_post of the best program so far (Taxi's M: at most ~190)
  evolve: [experiment=quick, select.top_k=0, compare_original=false, gp.pop=16, gp.generations=6, evaluator.batch=8,
           gp.fidelity.kind=halving, algo.frames=200000, algo.compile=false, +learner=pre_parity]
