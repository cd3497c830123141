# @package result
# inverted_double_pendulum (paper: near-optimal results (Sec. VI-A), Table II). python recipes/reproduce.py result=inverted_double_pendulum
# Re-run of 2026-12-24 (issue 35): validated selection (select's defaults: the hall of fame's top 4 and the
#   original retrained on 3 validation seeds, 1000 s + 250 + i) and the default learner (PPOConfig(): Normal,
#   constant lr, no observation normalisation, staggered starts), comparison on fresh seeds 1500-1504
#   (seed=1; 500-504 shaped the validation protocol). algo.compile=false, so the runs regenerate eager
#   anywhere (auto resolves eager at 30k/50k frames on CPU anyway).
# Budget (ours): 3 GP seeds x 16 programs x 4 generations, population jobs (evaluator.batch=16) and
#   successive halving, 1 seed x 30k PPO frames, then validation (4 programs + the original x 3 seeds x 30k);
#   comparison 5 seeds x 50k frames x 100 evaluation episodes, 6 rewards (original, the chosen program, LISR,
#   EORP, ReLara, ROSA; the original reward has no penalty terms: no no_penalty). Measured 2026-12-24, alone on the 2-core machine:
#   25 min (the three evolves with their validation 8 min, the comparison 17 min). The run before: about 40 min.
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: inverted_double_pendulum
env: inverted_double_pendulum
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 30k; comparison seeds 1500-1504 x 50k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false]
evolved: best
compare:
  overrides: [seed=1, seeds=5, eval_episodes=100, algo.frames=50000, algo.compile=false]
  rewards: [original, lisr, eorp, relara, rosa]   # its original reward has no penalty terms: no no_penalty
