# Validated selection (revolverl.api.config.SelectConfig, where every key is declared): after the last
# generation the top programs of the hall of fame and the original reward train again on validation seeds
# (1000 seed + 250 + i), and the program with the best paired advantage over the original is handed back.
#   select.top_k   hall-of-fame programs validated (0: no validation, the highest search fitness)
#   select.seeds   validation seeds (at most 250)
#   select.frames  frames per validation training (null: algo.frames)
#   select.metric  post (F_post, default) | fitness (the search's fitness.mode)
defaults:
  - schema
  - _self_
