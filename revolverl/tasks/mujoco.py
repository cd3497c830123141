"""The paper's eight MuJoCo v5 tasks.

Observation features are named after the model's joints, as in gymnasium's
documentation: a hinge or slide joint ``j`` gives ``j`` (its position) and
``j_vel``; a free joint on body ``b`` gives ``z_b``, ``qw_b`` … ``qz_b`` and
``vx_b`` … ``wz_b`` (the x, y positions the observation leaves out are not
features). Actions are ``ctrl_0`` … ``ctrl_{n-1}``. Env-computed quantities:
``x_velocity`` (and ``y_velocity``), ``ctrl_cost``, ``contact_cost``,
``is_healthy`` and ``healthy_reward`` where the env has them. The large derived
blocks (contact forces; Humanoid's inertia, com velocities, actuator forces)
are features only with ``derived_blocks=True``.

All eight are stepped in batch by default (``revolverl.envs.simulators.mujoco.MujocoSim``, the same
values as gymnasium's envs) where it reproduces their ``env_kwargs``
(:attr:`revolverl.envs.simulators.mujoco_envs.BatchedEnv.kwargs`); option
``batched_physics=False`` steps gymnasium's own envs.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from revolverl.tasks.base import Metric, StepBatch, Task, register

# mjtJoint: free=0, ball=1, slide=2, hinge=3
_FREE = 0


@functools.cache
def _model_layout(env_id: str) -> tuple[tuple[str, ...], tuple[str, ...], int]:
    """(qpos names, qvel names, action size) from the env's MuJoCo model."""
    env = gym.make(env_id)
    model = env.unwrapped.model
    qpos: list[str] = []
    qvel: list[str] = []
    for j in range(model.njnt):
        jname = model.joint(j).name
        if model.jnt_type[j] == _FREE:
            body = model.body(model.jnt_bodyid[j]).name
            qpos += [f"{c}_{body}" for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
            qvel += [f"{c}_{body}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
        else:
            qpos.append(jname)
            qvel.append(f"{jname}_vel")
    n_act = env.action_space.shape[0]
    env.close()
    return tuple(qpos), tuple(qvel), n_act


@dataclass
class MujocoTask(Task):
    """A MuJoCo v5 task whose observation starts with ``qpos[excluded:]`` then ``qvel``.

    Attributes:
        excluded: leading qpos entries the observation leaves out (x, or x and y).
        info_map: feature name -> (info key, sign) for env-computed quantities.
        healthy: whether the env has ``is_healthy``.
        penalty_keys: info keys of the (negative) penalty terms of the reward.
        blocks: derived observation blocks after qpos/qvel, ``(name, size)``.
        derived_blocks: expose those blocks as features.
    """

    excluded: int = 1
    info_map: dict[str, tuple[str, float]] = field(default_factory=dict)
    healthy: bool = False
    penalty_keys: tuple[str, ...] = ()
    blocks: tuple[tuple[str, int], ...] = ()
    derived_blocks: bool = False
    metric_kind: str = "forward"

    def __post_init__(self):
        if self.healthy and not self.env_kwargs.get("terminate_when_unhealthy", True):
            raise ValueError(f"env {self.name!r}: is_healthy is read from termination; keep terminate_when_unhealthy")

    @property
    def simulator(self) -> str:
        """``mujoco`` (batched physics) with option ``batched_physics`` on (the default), else ``gym``; the envs
        layer gives gymnasium's envs where batched physics does not reproduce the env with its ``env_kwargs``
        (:func:`revolverl.envs.simulators.simulator_of`). Only this class and :class:`PendulumTask` (which decode
        the raw observation and read the info as the batched step gives them) ask for ``mujoco``; a further
        subclass may read the env differently, so it gets ``gym``."""
        batched = self.options.get("batched_physics", True) and type(self) in (MujocoTask, PendulumTask)
        return "mujoco" if batched else "gym"

    @property
    def _layout(self):
        return _model_layout(self.env_id)

    @functools.cached_property  # read on every step (decode, info): built once from the fields
    def obs_names(self) -> list[str]:
        qpos, qvel, _ = self._layout
        names = list(qpos[self.excluded :]) + list(qvel)
        if self.derived_blocks:
            for block, size in self.blocks:
                names += [f"{block}_{i}" for i in range(size)]
        return names

    @property
    def action_names(self) -> list[str]:
        return [f"ctrl_{i}" for i in range(self._layout[2])]

    @property
    def obs_dim(self) -> int:
        qpos, qvel, _ = self._layout
        return len(qpos) - self.excluded + len(qvel) + sum(s for _, s in self.blocks)

    @property
    def info_features(self) -> dict[str, type]:
        out = {name: float for name in self.info_map}
        if self.healthy:
            out["is_healthy"] = bool
        return out

    @functools.cached_property
    def info_keys(self) -> list[str]:
        keys = {key for key, _ in self.info_map.values()} | set(self.penalty_keys)
        if self.metric_kind == "forward":
            keys.add("x_position")
        return sorted(keys)

    def info_values(self, b: StepBatch) -> dict[str, np.ndarray]:
        # a copy or a negation for the usual signs: a ufunc with a Python scalar costs twice as much on one env
        out = {name: _signed(b.info[key], sign) for name, (key, sign) in self.info_map.items()}
        if self.healthy:
            # these envs terminate exactly when unhealthy (terminate_when_unhealthy, the v5 default),
            # which saves evaluating the is_healthy property a second time per step
            out["is_healthy"] = ~b.terminated
        return out

    def metric_term(self, b: StepBatch) -> np.ndarray:
        if self.metric_kind == "forward":  # summed: final x minus initial x
            return b.info["x_position"] - b.info_prev["x_position"]
        if self.metric_kind == "torso_height":  # averaged: mean z of the torso
            return b.obs[:, self.obs_names.index("z_torso")]
        raise AssertionError(self.metric_kind)

    def penalty(self, b: StepBatch) -> np.ndarray:
        return -sum((b.info[k] for k in self.penalty_keys), np.zeros(len(b.reward)))

    @property
    def has_penalty(self) -> bool:
        return bool(self.penalty_keys)


_FORWARD = Metric("sum", 1.0, "distance travelled forward: final x minus initial x of the body", unit="m")


def physics_options(name: str, kw: dict) -> None:
    """Move the batched-physics switches out of a factory's ``kw`` into the task's ``options``.

    ``batched_physics`` (bool, default true): step the sub-envs with
    :class:`revolverl.envs.simulators.mujoco.MujocoSim` where it supports the task; ``physics_threads``
    (int >= 0, default 0: the usable cores, at most 8): its thread count. Absent keys stay absent.

    Raises:
        ValueError: a value of the wrong type.
    """
    opts = {}
    if "batched_physics" in kw:
        value = kw.pop("batched_physics")
        if not isinstance(value, bool):
            raise ValueError(f"env {name!r}: options.batched_physics={value!r}; accepted: true, false")
        opts["batched_physics"] = value
    if "physics_threads" in kw:
        value = kw.pop("physics_threads")
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"env {name!r}: options.physics_threads={value!r}; accepted: an int >= 0 (0: auto)")
        opts["physics_threads"] = value
    if opts:
        kw["options"] = {**kw.get("options", {}), **opts}


def _signed(v: np.ndarray, sign: float) -> np.ndarray:
    return v.copy() if sign == 1.0 else np.negative(v) if sign == -1.0 else sign * v


def _forward(name, env_id, excluded, info_map, healthy, penalty_keys, original, blocks=(), **options):
    physics_options(name, options)
    return MujocoTask(
        name=name,
        env_id=env_id,
        max_episode_steps=1000,
        metric=_FORWARD,
        original_program=original,
        excluded=excluded,
        info_map=info_map,
        healthy=healthy,
        penalty_keys=penalty_keys,
        blocks=blocks,
        **options,
    )


_CTRL = {"ctrl_cost": ("reward_ctrl", -1.0)}

# the v5 envs' own rewards over the info features, with their default weights (the costs are >= 0: ``ctrl_cost``
# is minus the env's ``reward_ctrl``; the double pendulum's penalties are its info's, <= 0); tests/test_tasks.py
# checks each against the env's reward
_ORIGINAL = {
    "ant": "sub(sub(add(x_velocity, healthy_reward), ctrl_cost), contact_cost)",
    "half_cheetah": "sub(x_velocity, ctrl_cost)",
    "hopper": "sub(add(x_velocity, healthy_reward), ctrl_cost)",
    "swimmer": "sub(x_velocity, ctrl_cost)",
    "humanoid": "sub(sub(add(mul(1.25, x_velocity), healthy_reward), ctrl_cost), contact_cost)",
    "humanoid_standup": "add(sub(sub(uph_reward, ctrl_cost), impact_cost), 1.0)",
    "inverted_pendulum": "healthy_reward",
    "inverted_double_pendulum": "add(add(healthy_reward, distance_penalty), velocity_penalty)",  # penalties <= 0
}


@register("ant")
def ant(derived_blocks: bool = False, **kw) -> Task:
    info = {"x_velocity": ("x_velocity", 1.0), "y_velocity": ("y_velocity", 1.0), **_CTRL}
    info["contact_cost"] = ("reward_contact", -1.0)
    info["healthy_reward"] = ("reward_survive", 1.0)
    return _forward(
        "ant", "Ant-v5", 2, info, True, ("reward_ctrl", "reward_contact"), _ORIGINAL["ant"], (("cfrc_ext", 78),),
        derived_blocks=derived_blocks, **kw,
    )  # fmt: skip


@register("half_cheetah")
def half_cheetah(**kw) -> Task:
    return _forward("half_cheetah", "HalfCheetah-v5", 1, {"x_velocity": ("x_velocity", 1.0), **_CTRL}, False,
                    ("reward_ctrl",), _ORIGINAL["half_cheetah"], **kw)  # fmt: skip


@register("hopper")
def hopper(**kw) -> Task:
    info = {"x_velocity": ("x_velocity", 1.0), **_CTRL, "healthy_reward": ("reward_survive", 1.0)}
    return _forward("hopper", "Hopper-v5", 1, info, True, ("reward_ctrl",), _ORIGINAL["hopper"], **kw)


@register("swimmer")
def swimmer(**kw) -> Task:
    info = {"x_velocity": ("x_velocity", 1.0), "y_velocity": ("y_velocity", 1.0), **_CTRL}
    return _forward("swimmer", "Swimmer-v5", 2, info, False, ("reward_ctrl",), _ORIGINAL["swimmer"], **kw)


_HUMANOID_BLOCKS = (("cinert", 130), ("cvel", 78), ("qfrc_actuator", 17), ("cfrc_ext", 78))


@register("humanoid")
def humanoid(derived_blocks: bool = False, **kw) -> Task:
    info = {"x_velocity": ("x_velocity", 1.0), "y_velocity": ("y_velocity", 1.0), **_CTRL}
    info["contact_cost"] = ("reward_contact", -1.0)
    info["healthy_reward"] = ("reward_survive", 1.0)
    return _forward("humanoid", "Humanoid-v5", 2, info, True, ("reward_ctrl", "reward_contact"),
                    _ORIGINAL["humanoid"], _HUMANOID_BLOCKS, derived_blocks=derived_blocks, **kw)  # fmt: skip


@register("humanoid_standup")
def humanoid_standup(derived_blocks: bool = False, **kw) -> Task:
    info = {
        "uph_reward": ("reward_linup", 1.0),
        "ctrl_cost": ("reward_quadctrl", -1.0),
        "impact_cost": ("reward_impact", -1.0),
    }
    physics_options("humanoid_standup", kw)
    return MujocoTask(
        name="humanoid_standup",
        env_id="HumanoidStandup-v5",
        max_episode_steps=1000,
        metric=Metric("mean", 1.0, "mean torso height z over the episode", unit="m"),
        excluded=2,
        info_map=info,
        penalty_keys=("reward_quadctrl", "reward_impact"),
        blocks=_HUMANOID_BLOCKS,
        derived_blocks=derived_blocks,
        metric_kind="torso_height",
        original_program=_ORIGINAL["humanoid_standup"],
        **kw,
    )


@dataclass
class PendulumTask(MujocoTask):
    """Inverted (double) pendulum: M is the pole's (tip's) uprightness averaged over the time limit."""

    double: bool = False

    @property
    def obs_names(self) -> list[str]:
        if not self.double:
            return super().obs_names
        # v5 observation: cart x, sin(angles), cos(angles), clipped velocities, constraint force
        return ["slider", "sin_hinge", "sin_hinge2", "cos_hinge", "cos_hinge2", "slider_vel", "hinge_vel",
                "hinge2_vel", "constraint_force"]  # fmt: skip

    @property
    def obs_dim(self) -> int:
        return 9 if self.double else 4

    def metric_term(self, b: StepBatch) -> np.ndarray:
        if not self.double:  # cos of the pole angle: 1 upright
            return np.cos(b.obs[:, 1])
        s1, s2, c1, c2 = b.obs[:, 1], b.obs[:, 2], b.obs[:, 3], b.obs[:, 4]
        return (c1 + (c1 * c2 - s1 * s2)) / 2.0  # tip height over its height when upright


@register("inverted_pendulum")
def inverted_pendulum(**kw) -> Task:
    physics_options("inverted_pendulum", kw)
    return PendulumTask(
        name="inverted_pendulum",
        env_id="InvertedPendulum-v5",
        max_episode_steps=1000,
        metric=Metric("sum", 1e-3, "pole uprightness cos(angle) averaged over 1000 steps (0 after a fall)", (0.0, 1.0)),
        excluded=0,
        info_map={"healthy_reward": ("reward_survive", 1.0)},
        metric_kind="pendulum",
        original_program=_ORIGINAL["inverted_pendulum"],
        **kw,
    )


@register("inverted_double_pendulum")
def inverted_double_pendulum(**kw) -> Task:
    info = {
        "healthy_reward": ("reward_survive", 1.0),
        "distance_penalty": ("distance_penalty", 1.0),
        "velocity_penalty": ("velocity_penalty", 1.0),
    }
    physics_options("inverted_double_pendulum", kw)
    return PendulumTask(
        name="inverted_double_pendulum",
        env_id="InvertedDoublePendulum-v5",
        max_episode_steps=1000,
        metric=Metric(
            "sum", 1e-3, "tip height over its upright height, averaged over 1000 steps (0 after a fall)", (0.0, 1.0)
        ),
        excluded=0,
        info_map=info,
        double=True,
        metric_kind="pendulum",
        original_program=_ORIGINAL["inverted_double_pendulum"],
        **kw,
    )
