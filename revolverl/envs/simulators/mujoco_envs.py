"""What gymnasium's MuJoCo v5 envs compute after the physics, vectorised: one :class:`BatchedEnv` per env id.

:class:`~revolverl.envs.simulators.mujoco.MujocoSim` runs the physics (gymnasium's
``_step_mujoco_simulation`` on each sub-env's own ``MjData``) and, for each sub-env, takes the
:data:`READS` its env names: a ``tracked`` reading before and after the physics (the position a
velocity is taken from), the others after. The env's ``step`` function then computes, for the whole
batch, what gymnasium's ``env.step`` returns: the observation, the reward, ``terminated`` and the
scalar info entries. Parameters are read off the env object (``env._ctrl_cost_weight`` ...), so the
``env_kwargs`` that only set them are reproduced (:attr:`BatchedEnv.kwargs` lists them per env; a task
with any other kwarg gets gymnasium's own envs).

Bit-identical to gymnasium: every function follows its env's float operations in their order and
dtypes: the control cost of Hopper, Walker2d, HalfCheetah, Swimmer and Ant is computed from the
action (float32 for a float32 action), Humanoid's and HumanoidStandup's from ``data.ctrl``
(float64); ``v ** 2`` of a numpy scalar is ``pow``, not ``v * v`` (InvertedDoublePendulum's
penalties); Humanoid's mass centre is gymnasium's ``mass_center`` on the batch's ``xipos`` rows. Info entries
that are not scalars (Humanoid's tendon arrays) or cost a norm per sub-env
(``distance_from_origin``) are left out (:attr:`BatchedEnv.info_keys`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import gymnasium as gym
import numpy as np

Reader = Callable[[gym.Env], np.ndarray]

#: per-sub-env readings, from the unwrapped env (``e.data`` after the physics); each flattened to a row
READS: dict[str, Reader] = {
    "qpos": lambda e: e.data.qpos,
    "qvel": lambda e: e.data.qvel,
    "x": lambda e: e.data.qpos[:1],
    "xy": lambda e: e.data.qpos[:2],
    "ctrl": lambda e: e.data.ctrl,
    "cfrc_ext": lambda e: e.data.cfrc_ext.ravel(),
    "cinert": lambda e: e.data.cinert[1:].ravel(),
    "cvel": lambda e: e.data.cvel[1:].ravel(),
    "qfrc_actuator": lambda e: e.data.qfrc_actuator[6:],
    "qfrc_constraint": lambda e: e.data.qfrc_constraint[:1],
    "site_xpos": lambda e: e.data.site_xpos[0],
    "body_xy": lambda e: e.data.body(e._main_body).xpos[:2],  # Ant's
    "xipos": lambda e: e.data.xipos.ravel(),  # Humanoid's mass centre, batched (_mass_center_xy)
}


class Outcome(NamedTuple):
    """What gymnasium's ``env.step`` returns for a batch (fresh arrays, ``[E, ...]``)."""

    obs: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    info: dict[str, np.ndarray]


#: a step function: (the first sub-env, holding the parameters; the readings; the action) -> outcome.
#: The readings are ``[E, size]`` arrays by :data:`READS` name, plus ``before`` (the tracked one before
#: the physics).
StepFn = Callable[[gym.Env, dict[str, np.ndarray], np.ndarray], Outcome]


@dataclass(frozen=True)
class BatchedEnv:
    """One MuJoCo env's step after the physics, vectorised.

    Attributes:
        reads: names in :data:`READS` taken after the physics.
        tracked: a name in :data:`READS` also taken before the physics (``r["before"]``), or None.
        step: computes the outcome from the readings.
        info_keys: the scalar info entries ``step`` gives (gymnasium's, less ``distance_from_origin``).
        kwargs: the env's ``env_kwargs`` that ``step`` reproduces (it reads them off the env). Others (an
            ``xml_file``, a ``render_mode``, Ant's or the humanoids' ``include_*_in_observation`` ...)
            change what the env computes, and get gymnasium's envs.
    """

    reads: tuple[str, ...]
    tracked: str | None
    step: StepFn
    info_keys: frozenset[str]
    kwargs: frozenset[str]


def _velocity(e: gym.Env, after: np.ndarray, before: np.ndarray) -> np.ndarray:
    """(position after - position before) / dt, ``[E, 1 or 2]``."""
    return (after - before) / e.dt


def _position(e: gym.Env, qpos: np.ndarray, excluded: int) -> np.ndarray:
    return qpos[:, excluded:] if e._exclude_current_positions_from_observation else qpos


def _action_cost(e: gym.Env, action: np.ndarray) -> np.ndarray:
    # control_cost(action): weight * sum(square(action)), in the action's dtype
    return e._ctrl_cost_weight * np.sum(np.square(action), axis=1)


def _planar(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray, healthy_kind: str) -> Outcome:
    # Hopper, Walker2d, HalfCheetah: forward reward on qpos[0], control cost and a healthy check: "state" (Hopper:
    # z, angle and every state entry), "z_angle" (Walker2d) or "" (HalfCheetah: none, and qvel is not clipped)
    qpos, qvel = r["qpos"], r["qvel"]
    x_velocity = _velocity(e, r["x"], r["before"])[:, 0]
    velocity = np.clip(qvel, -10, 10) if healthy_kind else qvel
    obs = np.concatenate((_position(e, qpos, 1), velocity), axis=1)
    forward = e._forward_reward_weight * x_velocity
    ctrl_cost = _action_cost(e, action)
    info = {"x_position": qpos[:, 0].copy(), "x_velocity": x_velocity, "reward_forward": forward}
    info["reward_ctrl"] = -ctrl_cost
    if not healthy_kind:
        return Outcome(obs, forward - ctrl_cost, np.zeros(len(qpos), dtype=bool), info)
    z, angle = qpos[:, 1], qpos[:, 2]
    (min_z, max_z), (min_a, max_a) = e._healthy_z_range, e._healthy_angle_range
    healthy = (min_z < z) & (z < max_z) & (min_a < angle) & (angle < max_a)
    if healthy_kind == "state":  # Hopper: every entry of state_vector()[2:] too
        state = np.concatenate((qpos, qvel), axis=1)[:, 2:]
        lo, hi = e._healthy_state_range
        healthy &= np.all((lo < state) & (state < hi), axis=1)
    survive = healthy * e._healthy_reward
    info["reward_survive"] = survive
    info["z_distance_from_origin"] = qpos[:, 1] - e.init_qpos[1]
    terminated = ~healthy & bool(e._terminate_when_unhealthy)
    return Outcome(obs, (forward + survive) - ctrl_cost, terminated, info)


def _swimmer(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    xy = r["xy"]
    velocity = _velocity(e, r["xy"], r["before"])
    forward = e._forward_reward_weight * velocity[:, 0]
    ctrl_cost = _action_cost(e, action)
    obs = np.concatenate((_position(e, r["qpos"], 2), r["qvel"]), axis=1)
    info = {"x_position": xy[:, 0].copy(), "y_position": xy[:, 1].copy(), "x_velocity": velocity[:, 0]}
    info |= {"y_velocity": velocity[:, 1], "reward_forward": forward, "reward_ctrl": -ctrl_cost}
    return Outcome(obs, forward - ctrl_cost, np.zeros(len(xy), dtype=bool), info)


def _ant(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    qpos, qvel = r["qpos"], r["qvel"]
    velocity = _velocity(e, r["body_xy"], r["before"])
    lo, hi = e._contact_force_range
    contact = np.clip(r["cfrc_ext"], lo, hi)  # contact_forces: every body's, the world's included
    parts = [_position(e, qpos, 2), qvel]
    if e._include_cfrc_ext_in_observation:
        parts.append(contact[:, 6:])  # contact_forces[1:]
    # is_healthy: all of state_vector() finite and min_z <= z <= max_z (inclusive, unlike Hopper's)
    min_z, max_z = e._healthy_z_range
    z = qpos[:, 2]
    healthy = np.isfinite(np.concatenate((qpos, qvel), axis=1)).all(axis=1) & (min_z <= z) & (z <= max_z)
    forward = velocity[:, 0] * e._forward_reward_weight
    survive = healthy * e._healthy_reward
    ctrl_cost = _action_cost(e, action)
    contact_cost = e._contact_cost_weight * np.sum(np.square(contact), axis=1)
    reward = (forward + survive) - (ctrl_cost + contact_cost)
    info = {"x_position": qpos[:, 0].copy(), "y_position": qpos[:, 1].copy(), "x_velocity": velocity[:, 0]}
    info |= {"y_velocity": velocity[:, 1], "reward_forward": forward, "reward_ctrl": -ctrl_cost}
    info |= {"reward_contact": -contact_cost, "reward_survive": survive}
    return Outcome(np.concatenate(parts, axis=1), reward, ~healthy & bool(e._terminate_when_unhealthy), info)


def _humanoid_obs(e: gym.Env, r: dict[str, np.ndarray]) -> np.ndarray:
    # Humanoid's and HumanoidStandup's _get_obs: position, velocity, then the included derived blocks
    parts = [_position(e, r["qpos"], 2), r["qvel"]]
    for block in ("cinert", "cvel", "qfrc_actuator", "cfrc_ext"):
        if getattr(e, f"_include_{block}_in_observation") is True:
            parts.append(r[block][:, 6:] if block == "cfrc_ext" else r[block])  # cfrc_ext[1:]
    return np.concatenate(parts, axis=1)


def _clipped_cost(weight: float, values: np.ndarray, bounds: tuple[float, float]) -> np.ndarray:
    # weight * sum(square(values)), clipped to bounds (the contact / impact cost of the humanoids)
    return np.clip(weight * np.sum(np.square(values), axis=1), *bounds)


def _mass_center_xy(e: gym.Env, xipos: np.ndarray) -> np.ndarray:
    # gymnasium's humanoid mass_center(model, data), einsum("b,bj->j", body_mass, xipos) / body_mass.sum(),
    # for [E, nbody * 3] rows of xipos: per sub-env it cost 6.5 us of numpy calls, twice a step
    mass = e.model.body_mass
    return (np.einsum("b,ebj->ej", mass, xipos.reshape(len(xipos), -1, 3)) / mass.sum())[:, 0:2]


def _humanoid(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    qpos = r["qpos"]
    velocity = _velocity(e, _mass_center_xy(e, r["xipos"]), _mass_center_xy(e, r["before"]))  # of the mass centre
    min_z, max_z = e._healthy_z_range
    z = qpos[:, 2]
    healthy = (min_z < z) & (z < max_z)
    forward = e._forward_reward_weight * velocity[:, 0]
    survive = healthy * e._healthy_reward
    ctrl_cost = e._ctrl_cost_weight * np.sum(np.square(r["ctrl"]), axis=1)  # of data.ctrl: float64
    contact_cost = _clipped_cost(e._contact_cost_weight, r["cfrc_ext"], e._contact_cost_range)
    reward = (forward + survive) - (ctrl_cost + contact_cost)
    info = {"x_position": qpos[:, 0].copy(), "y_position": qpos[:, 1].copy(), "x_velocity": velocity[:, 0]}
    info |= {"y_velocity": velocity[:, 1], "reward_survive": survive, "reward_forward": forward}
    info |= {"reward_ctrl": -ctrl_cost, "reward_contact": -contact_cost}
    return Outcome(_humanoid_obs(e, r), reward, ~healthy & bool(e._terminate_when_unhealthy), info)


def _humanoid_standup(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    qpos = r["qpos"]
    uph_cost = (qpos[:, 2] - 0) / e.model.opt.timestep
    quad_ctrl_cost = e._ctrl_cost_weight * np.square(r["ctrl"]).sum(axis=1)
    quad_impact_cost = _clipped_cost(e._impact_cost_weight, r["cfrc_ext"], e._impact_cost_range)
    reward = uph_cost - quad_ctrl_cost - quad_impact_cost + 1
    info = {"x_position": qpos[:, 0].copy(), "y_position": qpos[:, 1].copy()}
    info["z_distance_from_origin"] = qpos[:, 2] - e.init_qpos[2]
    info |= {"reward_linup": uph_cost, "reward_quadctrl": -quad_ctrl_cost, "reward_impact": -quad_impact_cost}
    return Outcome(_humanoid_obs(e, r), reward, np.zeros(len(qpos), dtype=bool), info)


def _inverted_pendulum(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    obs = np.concatenate((r["qpos"], r["qvel"]), axis=1)
    terminated = ~np.isfinite(obs).all(axis=1) | (np.abs(obs[:, 1]) > 0.2)
    reward = (~terminated).astype(np.int64)  # int(not terminated)
    return Outcome(obs, reward, terminated, {"reward_survive": reward})


def _pow2(v: np.ndarray) -> np.ndarray:
    # gymnasium squares numpy scalars: v ** 2 is the C library's pow(v, 2.0). An array's v ** 2 is v * v, and
    # np.power on an AVX-512 CPU takes a SIMD pow; both can differ from it in the last bit. math.pow is that pow.
    return np.array([math.pow(x, 2.0) for x in v.tolist()], dtype=np.float64).reshape(v.shape)


def _inverted_double_pendulum(e: gym.Env, r: dict[str, np.ndarray], action: np.ndarray) -> Outcome:
    qpos, qvel, site = r["qpos"], r["qvel"], r["site_xpos"]
    x, y = site[:, 0], site[:, 2]
    obs = np.concatenate(
        (qpos[:, :1], np.sin(qpos[:, 1:]), np.cos(qpos[:, 1:]), np.clip(qvel, -10, 10),
         np.clip(r["qfrc_constraint"], -10, 10)),
        axis=1,
    )  # fmt: skip
    terminated = y <= 1
    v1, v2 = qvel[:, 1], qvel[:, 2]
    dist_penalty = 0.01 * _pow2(x) + _pow2(y - 2)
    vel_penalty = 1e-3 * _pow2(v1) + 5e-3 * _pow2(v2)
    alive_bonus = e._healthy_reward * (~terminated).astype(np.int64)
    reward = alive_bonus - dist_penalty - vel_penalty
    info = {"reward_survive": alive_bonus, "distance_penalty": -dist_penalty, "velocity_penalty": -vel_penalty}
    return Outcome(obs, reward, terminated, info)


_FORWARD = frozenset(("x_position", "x_velocity", "reward_forward", "reward_ctrl"))
_HEALTHY_FORWARD = _FORWARD | {"reward_survive", "z_distance_from_origin"}
_PLANE = _FORWARD | {"y_position", "y_velocity"}
_CONTACT = _PLANE | {"reward_contact", "reward_survive"}
_STANDUP = ("x_position", "y_position", "z_distance_from_origin", "reward_linup", "reward_quadctrl", "reward_impact")
_X_READS = ("qpos", "qvel", "x")
_HUMANOID_READS = ("qpos", "qvel", "ctrl", "cinert", "cvel", "qfrc_actuator", "cfrc_ext")
_IDP_READS = ("qpos", "qvel", "site_xpos", "qfrc_constraint")
_IDP_INFO = frozenset(("reward_survive", "distance_penalty", "velocity_penalty"))

_RESET = ("frame_skip", "reset_noise_scale")
_EXCLUDE = "exclude_current_positions_from_observation"
_COMMON = frozenset((*_RESET, "forward_reward_weight", "ctrl_cost_weight", _EXCLUDE))
_HEALTHY = _COMMON | {"healthy_reward", "terminate_when_unhealthy", "healthy_z_range"}
_CONTACT_KW = _HEALTHY | {"contact_cost_weight"}
_STANDUP_KW = frozenset(
    (*_RESET, "ctrl_cost_weight", _EXCLUDE, "uph_cost_weight", "impact_cost_weight", "impact_cost_range")
)

#: env id -> its vectorised step
ENVS: dict[str, BatchedEnv] = {
    "Hopper-v5": BatchedEnv(
        _X_READS,
        "x",
        partial(_planar, healthy_kind="state"),
        _HEALTHY_FORWARD,
        _HEALTHY | {"healthy_angle_range", "healthy_state_range"},
    ),
    "Walker2d-v5": BatchedEnv(
        _X_READS, "x", partial(_planar, healthy_kind="z_angle"), _HEALTHY_FORWARD, _HEALTHY | {"healthy_angle_range"}
    ),
    "HalfCheetah-v5": BatchedEnv(_X_READS, "x", partial(_planar, healthy_kind=""), _FORWARD, _COMMON),
    "Swimmer-v5": BatchedEnv(("qpos", "qvel", "xy"), "xy", _swimmer, _PLANE, _COMMON),
    "Ant-v5": BatchedEnv(
        ("qpos", "qvel", "cfrc_ext", "body_xy"),
        "body_xy",
        _ant,
        _CONTACT,
        _CONTACT_KW | {"contact_force_range", "main_body"},
    ),
    "Humanoid-v5": BatchedEnv(
        (*_HUMANOID_READS, "xipos"), "xipos", _humanoid, _CONTACT, _CONTACT_KW | {"contact_cost_range"}
    ),
    "HumanoidStandup-v5": BatchedEnv(_HUMANOID_READS, None, _humanoid_standup, frozenset(_STANDUP), _STANDUP_KW),
    "InvertedPendulum-v5": BatchedEnv(
        ("qpos", "qvel"), None, _inverted_pendulum, frozenset(("reward_survive",)), frozenset(_RESET)
    ),
    "InvertedDoublePendulum-v5": BatchedEnv(
        _IDP_READS, None, _inverted_double_pendulum, _IDP_INFO, frozenset((*_RESET, "healthy_reward"))
    ),
}


def reproduces(env_id: object, env_kwargs: dict) -> bool:
    """Whether :data:`ENVS` steps ``env_id`` with these ``env_kwargs`` as gymnasium's env does.

    Examples:
        >>> reproduces("Hopper-v5", {"ctrl_cost_weight": 1e-3}), reproduces("Hopper-v5", {"xml_file": "h.xml"})
        (True, False)
    """
    spec = ENVS.get(env_id) if isinstance(env_id, str) else None
    return spec is not None and set(env_kwargs) <= spec.kwargs
