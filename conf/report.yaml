# recipes/report.py: tables and figures of a finished (or running) evolve run.
defaults:
  - report_schema   # run, out, top, compare: revolverl.api.result_config.ReportConfig
  - override hydra/job_logging: stdout   # no log file next to the report
  - _self_

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
