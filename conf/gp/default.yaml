# Genetic programming (revolverl.api.config.GPGroup): every key, its type, its default and its
# source are declared in the dataclasses, once; `schema` is their defaults (recipes/_common.py).
#   gp.pop, generations, cxpb, mutpb, tournament, elitism, hof_size   the evolution (EvolutionConfig;
#                                     pop 50, 100 generations, 0.8, 0.1, 5, 1: the paper's; hof_size ours)
#   gp.shape.min_height, max_height, mut_min_height, mut_max_height, max_tree_height, const_range
#                                     tree shape (GPConfig; ours: the paper gives no heights)
#   gp.fidelity.kind, eta, rungs      full (the paper) | halving: successive halving (Fidelity; ours)
#   gp.seed_programs                  programs put into generation 0: expressions, reward files or
#                                     original (the task's own reward as a program); [] (ours; the paper's
#                                     generation 0 is random trees only)
defaults:
  - schema
  - _self_
