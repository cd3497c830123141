# Everything in this process, one program after the other.
backend: serial
workers: 1
# (timeout does not apply: a call in this process cannot be stopped)
retries: 2         # further attempts for a training whose worker died or that timed out
timeout: null      # seconds one training may run before its worker is stopped (null: no limit)
batch: 1          # learners trained together in one population job (PPO): at most batch // fitness.seeds programs a job
