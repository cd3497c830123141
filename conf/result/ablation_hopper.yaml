# @package result
# The F_train ablation on a MuJoCo task (paper: Fig. 4, "20-30% fewer generations with F_train", run there
# on Ant and Humanoid; Hopper is the cheapest MuJoCo task here). python recipes/reproduce.py result=ablation_hopper
# Budget (ours): fitness.mode=total and post, 5 GP seeds each, 16 programs x 6 generations, population jobs
#   (evaluator.batch=16) and halving, 1 seed x 30k PPO frames (the hopper result's evolve budget; its
#   3 evolves of 4 generations took 2 min each), estimated ~30 min; measured 2026-12-19: one evolve of
#   6 generations took 13.7 min with CI beside it, the VM then ~3x slower than usual (bare mj_step
#   4,014 steps/s per core against 12,108): ~30-70 min for the 10 evolves, by the VM's speed.
# The level, 1.2 m forward (F_post of the best program so far), was set from the hopper result's search
#   logbooks (GP seeds 0-2, best F_post 0.92, 1.23 and 1.42 after 4 generations), not from any comparison run.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames per mode, on Ant and Humanoid.
name: ablation_hopper
env: hopper
budget: "2 modes x 5 GP seeds x 16 programs x 6 generations (population jobs, halving) x 1 seed x 30k frames"
paper_budget: "2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant, Humanoid)"
ablation:
  modes: [total, post]
  gp_seeds: [0, 1, 2, 3, 4]
  level: 1.2               # metres forward: F_post of the best program so far
  evolve: [experiment=quick, select.top_k=0, compare_original=false, gp.pop=16, gp.generations=6, evaluator.batch=16,
           gp.fidelity.kind=halving, algo.frames=30000, algo.compile=false, +learner=pre_parity]
