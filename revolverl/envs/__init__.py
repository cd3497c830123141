"""TorchRL env construction for tasks: the batched env, the reward transform, the metric."""

from revolverl.envs.batched import TaskEnv
from revolverl.envs.make import make_env, parse_reward
from revolverl.envs.transforms import EpisodeFitness, EpisodeStat, EvolvedReward, RewardSpec

__all__ = ["EpisodeFitness", "EpisodeStat", "EvolvedReward", "RewardSpec", "TaskEnv", "make_env", "parse_reward"]
