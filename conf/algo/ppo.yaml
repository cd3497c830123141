# PPO (revolverl.rl.PPOConfig): the paper's standard settings. Every reward of a task trains with the same ones.
name: ppo
frames: 1000000          # environment steps of one training run (paper: 1M)
frames_per_batch: 2048   # rollout size over all envs (paper: 2048)
num_envs: 16             # sub-envs stepped together in one process
num_workers: 1           # processes (TorchRL ParallelEnv) when > 1
epochs: 10
minibatch_size: 64
lr: 3.0e-4
anneal_lr: true          # linear decay to 0
gamma: 0.99
lmbda: 0.95              # GAE lambda
clip_epsilon: 0.2
entropy_coeff: 0.0
critic_coeff: 0.5
max_grad_norm: 0.5
normalize_advantage: true
normalize_obs: true      # running mean/std inside the policy
hidden: [64, 64]
activation: tanh
eval_episodes: 10        # deterministic episodes after training, for F_post
threads: 1               # torch threads per run (0: torch's default)
device: cpu
