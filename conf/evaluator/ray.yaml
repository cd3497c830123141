# Ray: an existing cluster (address: ray://host:10001 or auto), or a local Ray started here
# with `workers` CPUs (null: all cores). One CPU per training. Needs the `ray` extra.
backend: ray
workers: null
address: null
retries: 2         # further attempts for a training whose worker died or that timed out
timeout: null      # seconds one training may run before its worker is stopped (null: no limit)
batch: 1          # learners trained together in one population job (PPO): at most batch // fitness.seeds programs a job
