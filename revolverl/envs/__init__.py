"""The task env and its reward: one TorchRL env over pluggable simulators, the reward transform, the wrapper."""

from revolverl.envs.features import FeaturePlan
from revolverl.envs.make import make_env, parse_reward
from revolverl.envs.task_env import TaskEnv
from revolverl.envs.transforms import EvolvedReward, RewardSpec

__all__ = ["EvolvedReward", "FeaturePlan", "RewardSpec", "TaskEnv", "make_env", "parse_reward"]
