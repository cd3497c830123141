# Tracking (revolverl.tracking): wandb offline by default (nothing leaves the machine),
# `logger.mode=online` to sync, `logger.mode=disabled` for none. Plain files are always written.
mode: offline
project: revolverl
group: null
tags: []
