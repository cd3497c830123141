"""Taxi-v4 and Blackjack-v1 (gymnasium toy text)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from revolverl.tasks.base import Metric, StepBatch, Task, register


def native_options(name: str, native: bool, kw: dict) -> None:
    """Put the ``native`` switch (tensor simulator or gymnasium envs) into the task's ``options``.

    Raises:
        ValueError: ``native`` is not a bool.
    """
    if not isinstance(native, bool):
        raise ValueError(
            f"env {name!r}: options.native={native!r}; accepted: true (native simulator), false (gymnasium)"
        )
    kw["options"] = {**kw.get("options", {}), "native": native}


@dataclass
class TaxiTask(Task):
    """Taxi: M is the steps left (time limit minus steps used) on delivery, 0 otherwise.

    Observation features are the decoded state; the policy sees the state index (int64 ``[E, 1]``),
    which its networks read as a one-hot of the 500 states (``obs_categories``).
    ``passenger_loc`` 4 means the passenger is in the taxi (also the bool ``passenger_in_taxi``).
    """

    native_simulator: ClassVar[str] = "taxi"

    @property
    def obs_names(self) -> list[str]:
        return ["taxi_row", "taxi_col", "passenger_loc", "destination", "passenger_in_taxi"]

    @property
    def bool_obs(self) -> frozenset[str]:
        return frozenset({"passenger_in_taxi"})

    @property
    def action_names(self) -> list[str]:
        return [f"action_{a}" for a in ("south", "north", "east", "west", "pickup", "dropoff")]

    @property
    def discrete_actions(self) -> int:
        return 6

    @property
    def obs_dim(self) -> int:
        return 500

    @property
    def obs_categories(self) -> int:
        return 500

    def encode(self, raw: list) -> np.ndarray:
        return np.asarray(raw, dtype=np.int64).reshape(len(raw), 1)

    def decode(self, raw: list) -> np.ndarray:
        s = np.asarray(raw, dtype=np.int64)
        # gymnasium's encoding: ((taxi_row * 5 + taxi_col) * 5 + passenger_loc) * 4 + destination
        dest, s = s % 4, s // 4
        pas, s = s % 5, s // 5
        col, row = s % 5, s // 5
        return np.stack([row, col, pas, dest, pas == 4], axis=1).astype(np.float64)

    def metric_term(self, b: StepBatch) -> np.ndarray:
        # Taxi terminates only on a successful drop-off
        return b.terminated * (float(self.max_episode_steps) - b.elapsed)  # np.where's cost twice, on one env


# gymnasium's Taxi reward over the features: +20 for the delivery (a drop-off that leaves the passenger at
# the destination), -10 for a pick-up or drop-off that moves no passenger, else -1
_DELIVERED = ("and_(and_(action_dropoff, prev_passenger_in_taxi), "
              "and_(not_(passenger_in_taxi), eq(passenger_loc, destination)))")  # fmt: skip
_ILLEGAL = ("or_(and_(action_pickup, not_(and_(not_(prev_passenger_in_taxi), passenger_in_taxi))), "
            "and_(action_dropoff, not_(and_(prev_passenger_in_taxi, not_(passenger_in_taxi)))))")  # fmt: skip
_TAXI_ORIGINAL = f"if_float({_DELIVERED}, 20.0, if_float({_ILLEGAL}, -10.0, -1.0))"


@register("taxi")
def taxi(native: bool = True, **kw) -> Task:
    """Taxi-v4; ``native`` (default) steps the native simulator (``TaxiSim``), ``False`` gymnasium envs."""
    kw.setdefault("prev_features", True)
    native_options("taxi", native, kw)
    return TaxiTask(
        name="taxi",
        env_id="Taxi-v4",
        max_episode_steps=200,
        metric=Metric(
            "last", 1.0, "time limit minus steps used when the passenger is delivered, else 0", (0.0, None), "steps"
        ),
        original_program=_TAXI_ORIGINAL,
        **kw,
    )


@dataclass
class BlackjackTask(Task):
    """Blackjack: M is +1 for a win, -1 for a loss, 0 for a draw (the final reward of a hand)."""

    native_simulator: ClassVar[str] = "blackjack"

    @property
    def obs_names(self) -> list[str]:
        return ["player_sum", "dealer_card", "usable_ace"]

    @property
    def bool_obs(self) -> frozenset[str]:
        return frozenset({"usable_ace"})

    @property
    def action_names(self) -> list[str]:
        return ["action_stick", "action_hit"]

    @property
    def discrete_actions(self) -> int:
        return 2

    @property
    def obs_dim(self) -> int:
        return 32 + 11 + 2

    def encode(self, raw: list) -> np.ndarray:
        # one-hot of each part of the Tuple(Discrete(32), Discrete(11), Discrete(2)) observation
        s = np.asarray(raw, dtype=np.int64).reshape(len(raw), 3)
        out = np.zeros((len(raw), 45), dtype=np.float32)
        rows = np.arange(len(raw))
        out[rows, s[:, 0]] = 1.0
        out[rows, 32 + s[:, 1]] = 1.0
        out[rows, 43 + s[:, 2]] = 1.0
        return out

    def decode(self, raw: list) -> np.ndarray:
        return np.asarray(raw, dtype=np.float64).reshape(len(raw), 3)

    def metric_term(self, b: StepBatch) -> np.ndarray:
        return np.sign(b.reward).astype(np.float64)


@register("blackjack")
def blackjack(native: bool = True, **kw) -> Task:
    """Blackjack-v1; ``native`` (default) steps the native simulator (``BlackjackSim``), ``False`` gymnasium envs."""
    kw.setdefault("prev_features", True)
    native_options("blackjack", native, kw)
    return BlackjackTask(
        name="blackjack",
        env_id="Blackjack-v1",
        max_episode_steps=100,  # a hand ends long before; the env has no limit of its own
        metric=Metric("last", 1.0, "+1 win, -1 loss, 0 draw", (-1.0, 1.0)),
        **kw,
    )
