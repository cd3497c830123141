"""The feature plan: a task's named reward features of a transition (s, a, s'), on tensors, in one place.

What :attr:`Task.features` declares, computed from what a simulator gives: the decoded
observation columns of s' (and of s, as ``prev_<name>``), the action (one bool per discrete
action, one float per continuous component) and the task's info features. Used by the task env
(on torch tensors) and the gymnasium wrapper (on numpy arrays) alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from revolverl.tasks.base import Task


def _float32(v: torch.Tensor | np.ndarray) -> torch.Tensor | np.ndarray:
    return v.to(torch.float32) if isinstance(v, torch.Tensor) else np.asarray(v, dtype=np.float32)


class FeaturePlan:
    """Where each of ``names`` comes from, decided once per env.

    Args:
        task: the task.
        names: the features to compute (default: all of the task's).

    Raises:
        ValueError: a name the task does not have (listed with the accepted ones).

    Examples:
        >>> import torch
        >>> from revolverl import tasks
        >>> plan = FeaturePlan(tasks.get("cartpole"), ["pole_angle", "prev_pole_angle", "action_right"])
        >>> cols = [torch.tensor([0.5, 0.25])] * 4
        >>> out = plan(cols, [torch.zeros(2)] * 4, torch.tensor([1, 0]), {})
        >>> out["pole_angle"].tolist(), out["prev_pole_angle"].tolist(), out["action_right"].tolist()
        ([0.5, 0.25], [0.0, 0.0], [True, False])
    """

    def __init__(self, task: Task, names: list[str] | None = None):
        schema = task.features
        names = list(schema) if names is None else list(names)
        unknown = [n for n in names if n not in schema]
        if unknown:
            raise ValueError(f"features {unknown} are not features of env {task.name!r}; accepted: {list(schema)}")
        where: dict[str, tuple[str, int]] = {}
        for j, name in enumerate(task.obs_names):
            where[name] = ("obs", j)
            if task.prev_features:
                where[f"prev_{name}"] = ("prev", j)
        for k, name in enumerate(task.action_names):
            where[name] = ("action", k)
        self.discrete = task.discrete_actions
        # (name, source, column, is bool); info features come as the simulator computed them
        self.plan = [(n, *where.get(n, ("info", 0)), schema[n] is bool) for n in names]
        self.names = names
        self.needs_prev = any(src == "prev" for _, src, _, _ in self.plan)
        self.needs_obs = any(src == "obs" for _, src, _, _ in self.plan)
        self.needs_info = any(src == "info" for _, src, _, _ in self.plan)

    def __call__(
        self, obs: Sequence[torch.Tensor] | None, prev: Sequence[torch.Tensor] | None, action: torch.Tensor,
        info: dict[str, torch.Tensor], cast: bool = True,
    ) -> dict[str, torch.Tensor]:  # fmt: skip
        """The features ``[E]`` (float32 or bool) from the decoded columns of s' (``obs``) and s (``prev``).

        The inputs are torch tensors or numpy arrays, and so are the outputs. ``cast=False`` leaves each
        value in its source's dtype (one env's numpy path: the register machine casts as it loads, to the
        same float32 and bool values, and a cast of a 1-element array costs about as much as the load)."""
        out = {}
        for name, src, j, is_bool in self.plan:
            if src == "action":
                v = action == j if self.discrete else action[:, j]
            elif src == "info":
                v = info[name]
            else:
                v = (obs if src == "obs" else prev)[j]
            out[name] = v if not cast else (v != 0) if is_bool else _float32(v)
        return out
