# Everything in this process, one program after the other (timeout does not apply: a call in
# this process cannot be stopped). Keys: revolverl.api.config.EvaluatorConfig.
defaults:
  - schema
  - _self_

backend: serial
workers: 1
