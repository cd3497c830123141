"""``NativeTaskEnv``: a drop-in for :class:`~revolverl.envs.TaskEnv` that steps a native batched simulator."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Categorical
from torchrl.envs import EnvBase

from revolverl.envs.batched import check_env_args, output_specs
from revolverl.envs.native.base import NativeSim
from revolverl.envs.native.blackjack import BlackjackSim
from revolverl.envs.native.cartpole import CartPoleSim
from revolverl.envs.native.taxi import TaxiSim
from revolverl.tasks.base import Task
from revolverl.tasks.classic import CartPoleTask
from revolverl.tasks.toy_text import BlackjackTask, TaxiTask

# task class -> its simulator; the task names that have one, for messages
SIMULATORS: dict[type[Task], type[NativeSim]] = {
    TaxiTask: TaxiSim,
    BlackjackTask: BlackjackSim,
    CartPoleTask: CartPoleSim,
}
NATIVE_TASKS = ("taxi", "blackjack", "cartpole")


def simulator_for(task: Task) -> type[NativeSim]:
    """The native simulator class of ``task``.

    Raises:
        ValueError: the task has none (the message lists the tasks that do).
    """
    for cls, sim in SIMULATORS.items():
        if isinstance(task, cls):
            return sim
    raise ValueError(
        f"env {task.name!r} has no native simulator; accepted: {list(NATIVE_TASKS)} (or native=False for gymnasium)"
    )


class NativeTaskEnv(EnvBase):
    """``num_envs`` envs of ``task`` simulated as tensors on ``device``, batch size ``[num_envs]``.

    The same specs, output keys, dtypes and explicit partial resets (``_reset`` mask) as
    :class:`~revolverl.envs.TaskEnv`, with the same values for the same states and actions;
    only the randomness differs (one ``torch.Generator`` seeded with ``seed`` instead of
    one gymnasium seed per sub-env).

    Args:
        task: the task (``taxi``, ``blackjack`` or ``cartpole``).
        num_envs: envs stepped together.
        seed: seed of the generator that draws initial states (and Blackjack's cards).
        device: where the state lives and the outputs are written.
        features: the features to write (default: all of the task's).

    Attributes:
        sim: the simulator; its state tensors may be set directly (tests do, to start
            from given states).
    """

    def __init__(
        self,
        task: Task,
        num_envs: int = 1,
        seed: int = 0,
        device: str | torch.device = "cpu",
        features: list[str] | None = None,
    ):
        self.feature_names = check_env_args(task, num_envs, features)
        sim_cls = simulator_for(task)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.task = task
        self.num_envs = num_envs
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(int(seed))
        self.sim = sim_cls(task, num_envs, self.device, self.generator)
        self._elapsed = torch.zeros(num_envs, dtype=torch.int64, device=self.device)
        self._plan = self._feature_plan()
        self._need_prev = any(kind == "prev" for _, kind, _, _ in self._plan)
        self._need_obs = any(kind == "obs" for _, kind, _, _ in self._plan)
        self._make_specs()

    def _feature_plan(self) -> list[tuple[str, str, int, bool]]:
        # (name, "obs" | "prev" | "action", column or action index, is bool), mirroring Task.step_features
        task = self.task
        where: dict[str, tuple[str, int, bool]] = {}
        for j, name in enumerate(task.obs_names):
            where[name] = ("obs", j, name in task.bool_obs)
            if task.prev_features:
                where[f"prev_{name}"] = ("prev", j, name in task.bool_obs)
        for k, name in enumerate(task.action_names):
            where[name] = ("action", k, True)
        missing = [n for n in self.feature_names if n not in where]
        if missing:  # info features: none of the native tasks has any
            raise ValueError(f"features {missing} of env {task.name!r} are not computed by its native simulator")
        return [(n, *where[n]) for n in self.feature_names]

    def _make_specs(self) -> None:
        e = (self.num_envs,)
        self.observation_spec, self.reward_spec, self.done_spec = output_specs(self.task, e, self.feature_names)
        self.action_spec = Categorical(self.task.discrete_actions, shape=e, dtype=torch.int64)

    def _set_seed(self, seed: int | None) -> None:
        self.generator.manual_seed(0 if seed is None else int(seed))

    def _output(
        self,
        prev: list[torch.Tensor] | None,
        action: torch.Tensor,
        reward: torch.Tensor,
        terminated: torch.Tensor,
        truncated: torch.Tensor,
        metric: torch.Tensor,
    ) -> TensorDict:
        e, dev = self.batch_size, self.device
        cur = self.sim.decoded() if self._need_obs or (prev is None and self._need_prev) else None
        if prev is None:  # at reset, s and s' are the same state
            prev = cur
        feats = {}
        for name, kind, j, is_bool in self._plan:
            if kind == "action":
                feats[name] = action == j
            else:
                v = (cur if kind == "obs" else prev)[j]
                feats[name] = v != 0 if is_bool else v
        return TensorDict(
            {
                "observation": self.sim.observation(),
                "features": TensorDict(feats, batch_size=e, device=dev),
                "metric_term": metric.unsqueeze(-1),
                "reward_penalty": torch.zeros(*e, 1, device=dev),
                "reward": reward.unsqueeze(-1),
                "done": (terminated | truncated).unsqueeze(-1),
                "terminated": terminated.unsqueeze(-1),
                "truncated": truncated.unsqueeze(-1),
            },
            batch_size=e,
            device=dev,
        )

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict:
            mask = tensordict.get("_reset").reshape(self.num_envs).to(self.device)
        self.sim.reset(mask)
        self._elapsed = torch.zeros_like(self._elapsed) if mask is None else self._elapsed.masked_fill(mask, 0)
        n, dev = self.num_envs, self.device
        no = torch.zeros(n, dtype=torch.bool, device=dev)
        zero = torch.zeros(n, dtype=torch.float64, device=dev)
        # the features of a reset read action 0, as TaskEnv's (whose reset batch has zero actions)
        out = self._output(None, torch.zeros(n, dtype=torch.int64, device=dev), zero, no, no.clone(), zero)
        return out.exclude("reward")

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").to(self.device, torch.int64).reshape(self.num_envs)
        prev = self.sim.decoded() if self._need_prev else []
        reward, terminated = self.sim.step(action)
        self._elapsed = self._elapsed + 1
        # gymnasium's TimeLimit: truncated once the limit is reached, terminated or not
        truncated = self._elapsed >= self.task.max_episode_steps
        metric = self.sim.metric_term(reward, terminated, self._elapsed)
        return self._output(prev, action, reward, terminated, truncated, metric)
