"""BipedalWalker-v3 (Box2D)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from revolverl.tasks.base import Metric, StepBatch, Task, register

_OBS = [
    "hull_angle", "hull_angular_velocity", "vel_x", "vel_y",
    "hip_1_angle", "hip_1_speed", "knee_1_angle", "knee_1_speed", "leg_1_contact",
    "hip_2_angle", "hip_2_speed", "knee_2_angle", "knee_2_speed", "leg_2_contact",
] + [f"lidar_{i}" for i in range(10)]  # fmt: skip

#: The reward BipedalWalker gives when the hull touches the ground (the episode then ends in failure).
FALL_REWARD = -100.0


#: The hull's x position, read off the Box2D body after each reset and step (the observations hold no x).
HULL_X = "hull_x"


@dataclass
class BipedalWalkerTask(Task):
    """M is +1 when the walker reaches the end of the terrain, -1 otherwise (fall or time limit).

    Reaching the end is the one way the env terminates without the -100 fall reward. It is the paper's
    end goal, and at budgets that reach no end every episode scores -1, so M cannot tell rewards apart.
    The task therefore also reports ``hull_distance``: how far the hull travelled along x in the
    episode (its last x minus its x after the reset, in the env's units; the end of the terrain is
    about 84 from the start). The reward features stay the observations: the hull's x is no feature.
    """

    @property
    def info_keys(self) -> list[str]:
        return [HULL_X]

    def read_extra(self, env) -> dict[str, float]:
        return {HULL_X: float(env.unwrapped.hull.position[0])}

    @property
    def reported(self) -> dict[str, Metric]:
        along_x = Metric("sum", 1.0, "distance the hull travels along x in the episode", unit="Box2D units")
        return {"hull_distance": along_x}

    def reported_terms(self, b: StepBatch) -> dict[str, np.ndarray]:
        return {"hull_distance": b.info[HULL_X] - b.info_prev[HULL_X]}

    @property
    def obs_names(self) -> list[str]:
        return list(_OBS)

    @property
    def bool_obs(self) -> frozenset[str]:
        return frozenset({"leg_1_contact", "leg_2_contact"})

    @property
    def action_names(self) -> list[str]:
        return [f"ctrl_{i}" for i in range(4)]  # hip_1, knee_1, hip_2, knee_2 motor speeds

    @property
    def obs_dim(self) -> int:
        return 24

    def metric_term(self, b: StepBatch) -> np.ndarray:
        success = b.terminated & (b.reward != FALL_REWARD)
        return np.where(success, 1.0, -1.0)


@register("bipedal_walker")
def bipedal_walker(**kw) -> Task:
    return BipedalWalkerTask(
        name="bipedal_walker",
        env_id="BipedalWalker-v3",
        max_episode_steps=1600,
        metric=Metric("last", 1.0, "+1 on reaching the end of the terrain, -1 otherwise", (-1.0, 1.0)),
        **kw,
    )
