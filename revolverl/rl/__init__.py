"""Policy learners on TorchRL."""

from revolverl.rl.ppo import PPOConfig, TrainResult, evaluate, train

__all__ = ["PPOConfig", "TrainResult", "evaluate", "train"]
