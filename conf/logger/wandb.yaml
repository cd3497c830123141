# Tracking (revolverl.runtime.tracking; keys in revolverl.api.config.LoggerConfig): wandb offline by
# default (nothing leaves the machine), `logger.mode=online` to sync, `logger.mode=disabled` for none.
# Plain files are always written.
defaults:
  - schema
  - _self_
