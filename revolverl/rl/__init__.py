"""Policy learners on TorchRL: PPO (the paper's learner) and DQN (its cross-algorithm check)."""

from revolverl.rl.algos import ALGOS, AlgoConfig, algo_config, algo_dict
from revolverl.rl.dqn import DQNConfig
from revolverl.rl.episodes import evaluate
from revolverl.rl.population import train_population, train_population_until
from revolverl.rl.ppo import PPOConfig, PPOLearner, train
from revolverl.rl.record import TrainResult, seed_run

__all__ = [
    "ALGOS",
    "AlgoConfig",
    "DQNConfig",
    "PPOConfig",
    "PPOLearner",
    "TrainResult",
    "algo_config",
    "algo_dict",
    "evaluate",
    "seed_run",
    "train",
    "train_population",
    "train_population_until",
]
