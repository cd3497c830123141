# DQN (revolverl.rl.DQNConfig), for discrete-action tasks: the paper's cross-algorithm check on Taxi.
# Usual DQN settings for small discrete tasks; every reward of a task trains with the same ones.
name: dqn
frames: 500000
num_envs: 8
frames_per_batch: 32     # collected between rounds of updates (4 steps x 8 envs)
updates_per_batch: 4     # one gradient step per 8 frames
buffer_size: 100000
batch_size: 64
learning_starts: 1000    # frames before the first update
lr: 1.0e-3
gamma: 0.99
max_grad_norm: 10.0
target_update: 1000      # gradient steps between hard target-network updates
eps_init: 1.0
eps_end: 0.05
exploration_fraction: 0.2  # of frames, linear annealing of epsilon
double_dqn: false
loss_function: smooth_l1   # Huber
hidden: [64, 64]
activation: relu
eval_episodes: 10        # greedy episodes after training, for F_post
threads: 1
device: cpu
