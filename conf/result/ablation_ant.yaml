# @package result
# The F_train ablation on Ant, where the paper ran it (paper: Fig. 4, "20-30% fewer generations with F_train",
# claim 13; issue 33). python recipes/reproduce.py result=ablation_ant
# Budget (ours): fitness.mode=total and post, 8 GP seeds each, 16 programs x 8 generations, population jobs
#   (evaluator.batch=16) and halving, 1 seed x 30k PPO frames: the ant result's evolve budget with 8 generations,
#   so that a 25% saving is 2 generations, and 8 seeds an arm (arms paired by their shared generation 0 cannot
#   give p below 2/2^n over n seeds: 0.0078 at 8). No validation (select.top_k=0, compare_original=false): the
#   measure is the search's best F_post so far per generation. The default learner, eager.
# The level, 2.0 m forward (F_post of the best program so far), was set from the ant result's search logbooks
#   of 2026-12-24 before this run (GP seeds 0-2: best F_post 1.40, 1.08 and 1.61 in generation 0; 1.40, 2.06
#   and 6.64 after 4 generations, 2.0 first reached in generations -, 1 and 2), not from any comparison run.
# Measured (2026-12-25): about 1h50 of evolves (03:35-05:13, then resumed 05:28-05:41 after the session that ran it
#   ended; a clean-clone CI ran beside it 04:07-04:32): 4-7 min an evolve alone, up to 13 beside CI, 12.2M frames in
#   all (the estimate had been 3 1/4 h). The arms ran seed by seed.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames per mode, on Ant and Humanoid.
name: ablation_ant
env: ant
budget: "2 modes x 8 GP seeds x 16 programs x 8 generations (population jobs, halving) x 1 seed x 30k frames"
paper_budget: "2 modes x 50 programs x 100 generations x 10 seeds x 1M frames (Ant, Humanoid)"
ablation:
  modes: [total, post]
  gp_seeds: [0, 1, 2, 3, 4, 5, 6, 7]
  level: 2.0               # metres forward: F_post of the best program so far
  evolve: [experiment=quick, select.top_k=0, compare_original=false, gp.pop=16, gp.generations=8, evaluator.batch=16,
           gp.fidelity.kind=halving, algo.frames=30000, algo.compile=false]
