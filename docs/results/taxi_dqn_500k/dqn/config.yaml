env:
  name: taxi
  options:
    native: true
  quick_frames: 200000
  task: null
algo:
  name: dqn
  frames: 500000
  num_envs: 8
  frames_per_batch: 32
  updates_per_batch: 8
  buffer_size: 100000
  batch_size: 32
  learning_starts: 100
  lr: 0.0001
  gamma: 0.99
  max_grad_norm: 10.0
  target_update: 2500
  eps_init: 1.0
  eps_end: 0.05
  exploration_fraction: 0.1
  double_dqn: false
  loss_function: smooth_l1
  hidden:
  - 64
  - 64
  activation: relu
  eval_episodes: 10
  threads: 1
  device: cpu
evaluator:
  backend: processes
  workers: null
  address: null
  retries: 2
  timeout: null
  batch: 1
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
- expr:-1.0
seeds: 6
seed: 0
eval_episodes: 100
threshold: 0.9
permutations: 100000
resume: null
