# @package result
# humanoid_standup (paper: Fig. 2, Table II; claim 18: its evolved reward is a product of two state variables). python recipes/reproduce.py result=humanoid_standup
# Issue 33: validated selection (select's defaults: the hall of fame's top 4 and the original retrained on 3
#   validation seeds) and the default learner, comparison on fresh seeds 1500-1504 (seed=1). Batched physics
#   (the default). Eager throughout (algo.compile=false). The evolve's 30k frames per learner are under auto's
#   32,768, where the compile does not pay; at the comparison's 50k it would pay, and auto would compile, but
#   a committed result pins eager so that its runs regenerate on any machine (the compiled step differs from
#   the eager one by about 1e-7, and inductor's code by the CPU): the choice of issue 36, kept here.
# Budget (ours): 3 GP seeds x 16 programs x 4 generations, population jobs (evaluator.batch=16) and
#   successive halving, 1 seed x 30k PPO frames, then validation (4 programs + the original x 3 seeds x 30k);
#   comparison 5 seeds x 50k frames x 100 evaluation episodes, 7 rewards (original, no_penalty, the chosen
#   program, LISR, EORP, ReLara, ROSA): Ant's budget. Estimated from the measured rate (4.2k frames/s for
#   2 x 8 learners) about 2 3/4 h; LISR and EORP cost the most. Measured (2026-12-24/25, over two sessions): about
#   1 3/4 h. The evolves with their validation took 14, 28 and 19 min (the first two partly paused while CI ran;
#   the second's validation finished after the resume, from its journal), the comparison 49 min (EORP about 6 min a
#   training, LISR 3-5, two at a time).
# ReLara's reward agent normalises its input (baselines.relara.normalize_obs=true): the default learner does not
#   normalise observations, and Humanoid's reach about 4,000; an RA without it went NaN in its second update on
#   every seed (2026-12-24, the first comparison; the PA's Normal policy trains on them unnormalised).
# Budget (paper): 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames.
name: humanoid_standup
env: humanoid_standup
budget: "evolve 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 30k; comparison seeds 1500-1504 x 50k frames x 100 episodes"
paper_budget: "evolve 50 programs x 100 generations x 10 seeds x 1M frames; comparison 50 seeds x 1M frames"
gp_seeds: [0, 1, 2]
evolve: [experiment=quick, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
         algo.frames=30000, algo.compile=false]
evolved: best
compare:
  overrides: [seed=1, seeds=5, eval_episodes=100, algo.frames=50000, algo.compile=false, baselines.relara.normalize_obs=true]
  rewards: [original, no_penalty, lisr, eorp, relara, rosa]
