# Genetic programming (revolverl.gp.EvolutionConfig): the paper's settings.
pop: 50
generations: 100
cxpb: 0.8          # one-point subtree crossover probability
mutpb: 0.1         # subtree mutation probability
tournament: 5
elitism: 1
hof_size: 10
min_height: 1      # half-and-half initial trees
max_height: 4
mut_min_height: 0  # subtrees grown by mutation
mut_max_height: 2
max_tree_height: 17  # static limit on crossover and mutation
const_range: [-1.0, 1.0]
fidelity: full     # full (the paper): every program trains algo.frames | halving: successive halving (below)
halving_eta: 4     # halving: the best 1/eta of a rung go on, with eta times the budget
halving_rungs: 2   # halving: budget levels; the lowest is eta**-(rungs-1) of algo.frames (1/4 by default:
                   # a 1/9 rung is too short for Taxi's quick 200k frames, bench/README.md)
