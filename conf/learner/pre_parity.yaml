# @package algo
# The PPO learner as it was before the parity issue (34), which the results committed before 2026-12-24 trained
# with; their conf/result/*.yaml add it as +learner=pre_parity, so they regenerate as they were made. Since then
# the defaults are SB3's (docs/results/ppo_parity/): staggered starts, an unsquashed Normal, a constant lr and,
# for continuous control, no observation normalisation.
stagger_starts: false   # the training sub-envs reset together
dist: tanh_normal       # a tanh-squashed Normal policy
anneal_lr: true         # the learning rate annealed to 0
normalize_obs: true     # running observation normalisation
