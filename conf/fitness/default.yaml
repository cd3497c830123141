# Fitness of a reward program: F averaged over training seeds (revolverl.fitness).
mode: total        # total (F_train + F_post) | post | train
seeds: 10          # training seeds per program (paper: 10)
worst: -1.0e9      # fitness of a program whose training fails or is non-finite
