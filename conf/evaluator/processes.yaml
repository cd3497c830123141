# One worker process per core (workers: null); batch: auto trains PPO programs as population jobs
# spread over the workers (single runs for DQN).
# Keys (backend, workers, address, retries, timeout, batch): revolverl.api.config.EvaluatorConfig.
defaults:
  - schema
  - _self_

backend: processes
