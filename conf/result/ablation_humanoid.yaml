# @package result
# The F_train ablation on Humanoid, the paper's second ablation env (paper: Fig. 4 and Sec. VI-E: "20-30% fewer
# generations" and "+15% final episodic fitness with F_train", claims 13 and 14; issue 33).
# python recipes/reproduce.py result=ablation_humanoid
# Budget (ours): ablation_ant's, on Humanoid: fitness.mode=total and post, 8 GP seeds each, 16 programs x 8
#   generations, population jobs (evaluator.batch=16) and halving, 1 seed x 30k PPO frames; no validation
#   (select.top_k=0, compare_original=false): the measures are the search's best F_post so far per generation and
#   the final one. The default learner, eager.
# The level, 0.63 m forward (F_post of the best program so far), was set from the humanoid result's search
#   logbooks of 2026-12-24 before this run: GP seeds 0-2 had a best F_post of 0.60, 0.11 and 0.62 in generation 0
#   and 0.63, 0.29 and 0.62 after 4 generations; 0.63 is the highest any of them reached (seed 0, generation 2),
#   above every generation 0's best.
# Wall time: about 75 min measured (2026-12-25, 01:42-03:25 less two pauses of about 13 min each for CI; 3.3-5 min
#   an evolve alone, up to 18 beside CI). Estimated beforehand at about 1 3/4 h from the humanoid result's evolves.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames per mode, on Ant and Humanoid.
name: ablation_humanoid
env: humanoid
budget: "2 modes x 8 GP seeds x 16 programs x 8 generations (population jobs, halving) x 1 seed x 30k frames"
paper_budget: "2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant, Humanoid)"
ablation:
  modes: [total, post]
  gp_seeds: [0, 1, 2, 3, 4, 5, 6, 7]
  level: 0.63              # metres forward: F_post of the best program so far
  evolve: [experiment=quick, select.top_k=0, compare_original=false, gp.pop=16, gp.generations=8, evaluator.batch=16,
           gp.fidelity.kind=halving, algo.frames=30000, algo.compile=false]
