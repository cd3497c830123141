# recipes/reproduce.py: one result of the results book (docs/results/<name>/), from conf/result/<name>.yaml.
defaults:
  - reproduce_schema   # out, work, progress, extra: revolverl.api.result_config (the result's keys too)
  - _self_
  - result: taxi
  - override hydra/job_logging: stdout

# out: docs/results/<name> (committed); work: outputs/reproduce/<name> (the stages' full run folders:
# a killed run resumes from here); extra.evolve / extra.compare: appended to every evolve / comparison
# (compare, dqn, sb3_dqn), e.g. "extra.compare=['seeds=2','algo.frames=4096']"; extra.sb3_dqn.frames,
# .seeds, .eval_episodes: SB3's DQN alone, after extra.compare.

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
