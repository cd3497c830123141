# Hydra multirun jobs as SLURM jobs (hydra-submitit-launcher, extra `launchers`):
#   python recipes/evolve.py -m hydra/launcher=slurm env=ant,humanoid seed=0,1,2
# One job per (env, seed); each evolves with a process pool over its allocated cores.
defaults:
  - submitit_slurm
timeout_min: 10080      # 7 days: the paper's runs took 7-12 days per environment
cpus_per_task: 32
mem_gb: 64
nodes: 1
tasks_per_node: 1
partition: null
