env:
  name: humanoid
  options: {}
  quick_frames: 100000
  rates:
    population: 2800.0
    single: 2400.0
  task: null
algo:
  name: ppo
  frames: 30000
  frames_per_batch: 2048
  num_envs: 16
  num_workers: 1
  stagger_starts: true
  epochs: 10
  minibatch_size: 64
  lr: 0.0003
  anneal_lr: false
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  normalize_obs: false
  normalize_reward: false
  reward_clip: 10.0
  hidden:
  - 64
  - 64
  activation: tanh
  dist: normal
  eval_episodes: 10
  threads: 1
  device: cpu
  compile: false
gp:
  pop: 16
  generations: 4
  cxpb: 0.8
  mutpb: 0.1
  tournament: 5
  elitism: 1
  hof_size: 10
  shape:
    min_height: 1
    max_height: 4
    mut_min_height: 0
    mut_max_height: 2
    max_tree_height: 17
    const_range:
    - -1.0
    - 1.0
  fidelity:
    kind: halving
    eta: 4
    rungs: 2
  seed_programs: []
fitness:
  mode: total
  seeds: 1
  worst: -1000000000.0
evaluator:
  backend: processes
  workers: null
  address: null
  retries: 2
  timeout: null
  batch: 16
logger:
  mode: disabled
  project: revolverl
  group: null
  tags: []
select:
  top_k: 4
  seeds: 3
  frames: 50000
  metric: post
seed: 1
resume: null
compare_original: true
