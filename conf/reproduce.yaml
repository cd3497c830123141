# recipes/reproduce.py: one result of the results book (docs/results/<name>/), from conf/result/<name>.yaml.
defaults:
  - _self_
  - result: taxi
  - override hydra/job_logging: stdout

out: docs/results/${result.name}    # the small text runs, tables and figures (committed)
work: outputs/reproduce/${result.name}   # the stages' full run folders (journals; a killed run resumes from here)
progress: true
extra:               # appended to every stage of its kind (a smaller budget, a quick smoke test)
  evolve: []         # evolve overrides, e.g. "extra.evolve=['gp.pop=4','gp.generations=1']"
  compare: []        # every comparison's overrides (compare, dqn, sb3_dqn), e.g. "extra.compare=['seeds=2','algo.frames=4096']"
  sb3_dqn: {frames: null, seeds: null, eval_episodes: null}   # set: SB3's DQN alone, after extra.compare (e.g. extra.sb3_dqn.frames=2000)

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
