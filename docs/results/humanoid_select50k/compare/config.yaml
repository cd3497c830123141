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
  frames: 50000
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
evaluator:
  backend: processes
  workers: null
  address: null
  retries: 2
  timeout: null
  batch: auto
logger:
  mode: disabled
  project: revolverl
  group: null
  tags: []
baselines:
  eorp:
    population: 10
    offspring: 10
    generations: 4
    sigma: 0.2
    candidate_frames: 0.1
    original: true
    bias: true
    features: null
    normalize: true
    scale_frames: 2048
    window: 0.1
    smooth: 10
    time_fraction: 0.9
    select: behaviour
  lisr:
    pop: 5
    elites: 1
    tournament: 3
    segment: 0
    min_height: 1
    max_height: 3
    cxpb: 1.0
    mutpb: 1.0
    const_range:
    - -1.0
    - 1.0
    features: observation
    inherit_policy: true
  relara:
    beta: 0.2
    shaping_scale: 1.0
    sample_shaping: true
    lr: 0.0003
    hidden:
    - 256
    - 256
    activation: relu
    gamma: null
    lmbda: null
    epochs: null
    minibatch_size: null
    clip_epsilon: null
    entropy_coeff: null
    anneal_lr: null
    normalize_obs: null
  rosa:
    num_shaping_actions: 2
    switch_cost: 1.0
    bonus_coeff: 1.0
    potential_scale: 1.0
    potential_hidden:
    - 64
    - 64
    rnd_lr: 0.0001
    rnd_embedding: 64
    lr: null
    epochs: null
    entropy_coeff: 0.01
rewards:
- original
- expr:sub(healthy_reward, qz_torso)
seeds: 5
seed: 1
eval_episodes: 100
threshold: 0.9
permutations: 100000
resume: null
