"""Policy learners: PPO on TorchRL (the paper's learner), DQN on TorchRL and stable-baselines3's DQN (its
cross-algorithm check)."""

from revolverl.rl.algos import ALGOS, AlgoConfig, algo_config, algo_dict
from revolverl.rl.dqn import DQNConfig
from revolverl.rl.episodes import evaluate
from revolverl.rl.population import train_population, train_population_until
from revolverl.rl.ppo import PPOConfig, PPOLearner, train
from revolverl.rl.record import TrainResult, seed_run
from revolverl.rl.sb3 import SB3DQNConfig

__all__ = [
    "ALGOS",
    "AlgoConfig",
    "DQNConfig",
    "PPOConfig",
    "PPOLearner",
    "SB3DQNConfig",
    "TrainResult",
    "algo_config",
    "algo_dict",
    "evaluate",
    "seed_run",
    "train",
    "train_population",
    "train_population_until",
]
