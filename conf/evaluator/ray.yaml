# Ray: an existing cluster (evaluator.address: ray://host:10001 or auto), or a local Ray started
# here with `workers` CPUs (null: all cores). One CPU per training. Needs the `ray` extra.
# Keys: revolverl.api.config.EvaluatorConfig.
defaults:
  - schema
  - _self_

backend: ray
