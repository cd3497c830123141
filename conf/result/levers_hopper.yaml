# @package result
# Two levers of the search on Hopper (issue 35), each an arm beside the plain search, compared by the validated
# outcome: the chosen program's F_post on the validation seeds. python recipes/reproduce.py result=levers_hopper
#   plain         the hopper result's evolve as it is
#   seeded        gp.seed_programs=[original]: the task's own reward (forward + healthy - control cost, as a
#                 program over the features) in generation 0
#   reward_scale  algo.normalize_reward=true: rewards divided by a running std of the discounted return (SB3's
#                 VecNormalize), in every training of the arm, the validation's original reward's too
# Budget (ours): 3 arms x 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 30k frames, then
#   validation (4 programs + the original x 3 seeds x 30k): the hopper result's evolve budget. Paired by GP seed:
#   the arms share generation 0's random trees (seeded: its first program is the original instead).
#   18 min measured (2026-12-24, about 3 of them with tests beside it).
# Budget (paper): not in the paper (seeding and reward scale are ours).
name: levers_hopper
env: hopper
budget: "3 arms (plain, seeded, reward_scale) x 3 GP seeds x 16 programs x 4 generations (population jobs, halving) x 1 seed x 30k frames, validation 4 programs + original x 3 seeds x 30k"
paper_budget: "not in the paper"
ablation:
  arms:
    plain: []
    seeded: ["gp.seed_programs=[original]"]
    reward_scale: [algo.normalize_reward=true]
  gp_seeds: [0, 1, 2]
  evolve: [experiment=quick, gp.pop=16, gp.generations=4, evaluator.batch=16, gp.fidelity.kind=halving,
           algo.frames=30000, algo.compile=false]
