# @package result
# Reward scale on Taxi (issue 35): a constant -0.21 a step beat -1 a step (180 against 131), so scale is a knob the
# search spends generations on. algo.normalize_reward=true takes it away (rewards divided by a running std of the
# discounted return, SB3's VecNormalize); compared by the validated outcome, the chosen program's F_post on the
# validation seeds. python recipes/reproduce.py result=reward_scale_taxi
# Budget (ours): 2 arms x 3 GP seeds x the taxi result's evolve (24 programs x 6 generations, halving, 1 seed x 200k
#   frames), then validation (4 programs + the original x 3 seeds x 200k).
#   21 min measured (2026-12-24, about 1 of them with tests beside it).
# Budget (paper): not in the paper (ours).
name: reward_scale_taxi
env: taxi
budget: "2 arms (plain, reward_scale) x 3 GP seeds x 24 programs x 6 generations (halving) x 1 seed x 200k frames, validation 4 programs + original x 3 seeds x 200k"
paper_budget: "not in the paper"
ablation:
  arms:
    plain: []
    reward_scale: [algo.normalize_reward=true]
  gp_seeds: [0, 1, 2]
  evolve: [experiment=quick, gp.pop=24, gp.generations=6, evaluator.batch=12, gp.fidelity.kind=halving,
           algo.frames=200000, algo.compile=false]
