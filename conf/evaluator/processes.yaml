# One worker process per core (workers: null), each training one program at a time.
backend: processes
workers: null
retries: 2         # further attempts for a training whose worker died or that timed out
timeout: null      # seconds one training may run before its worker is stopped (null: no limit)
batch: 1          # learners trained together in one population job (PPO): at most batch // fitness.seeds programs a job
