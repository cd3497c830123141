# One worker process per core (workers: null), each training one program at a time.
# Keys (backend, workers, address, retries, timeout, batch): revolverl.api.config.EvaluatorConfig.
defaults:
  - schema
  - _self_

backend: processes
