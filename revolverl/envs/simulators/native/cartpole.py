"""CartPole-v1 batched: gymnasium's equations, operation for operation, in float64."""

from __future__ import annotations

import math

import numpy as np
import torch

from revolverl.envs.simulators.native.base import NativeSim, env_options
from revolverl.tasks.base import Task

# gymnasium's CartPoleEnv constants, computed the same way
GRAVITY = 9.8
MASSCART = 1.0
MASSPOLE = 0.1
TOTAL_MASS = MASSPOLE + MASSCART
LENGTH = 0.5  # half the pole's length
POLEMASS_LENGTH = MASSPOLE * LENGTH
FORCE_MAG = 10.0
TAU = 0.02
THETA_THRESHOLD = 12 * 2 * math.pi / 360
X_THRESHOLD = 2.4


class CartPoleSim(NativeSim):
    """CartPole-v1 (euler integrator, reward 1 per step): state ``x, x_dot, theta, theta_dot``, float64 ``[E]`` each.

    Every arithmetic step is the one gymnasium does on its float64 state, in the same
    order, so the state matches it bit for bit on CPU. The one exception is the sine
    and cosine: torch's vectorised kernels round differently from libm in about 0.2%
    of arguments (1 ulp), which the unstable dynamics amplify, so on CPU they are
    computed with numpy (libm, as gymnasium) on the tensors' memory. On CUDA torch's
    own are used: the state then agrees to within rounding, not bit for bit.
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device):
        super().__init__(task, num_envs, seed, device)
        if env_options(task):
            raise ValueError(f"env {task.name!r}: the native simulator reproduces {task.env_id}'s default options only")
        zeros = torch.zeros(num_envs, dtype=torch.float64, device=self.device)
        self.x, self.x_dot, self.theta, self.theta_dot = zeros, zeros.clone(), zeros.clone(), zeros.clone()
        # gymnasium's reward is 0 on steps taken after termination without a reset
        self.terminated_before = torch.zeros(num_envs, dtype=torch.bool, device=self.device)
        # divisors as device tensors: CUDA turns division by a host scalar into multiplication by its reciprocal
        self._total_mass = torch.tensor(TOTAL_MASS, dtype=torch.float64, device=self.device)
        self._cpu = self.device.type == "cpu"

    @property
    def state(self) -> torch.Tensor:
        """The state, float64 ``[E, 4]`` (a copy).

        Assigning it (e.g. gymnasium's ``env.unwrapped.state`` of each env) starts new episodes there.
        """
        return torch.stack([self.x, self.x_dot, self.theta, self.theta_dot], dim=1)

    @state.setter
    def state(self, value: torch.Tensor) -> None:
        value = torch.as_tensor(value, dtype=torch.float64, device=self.device).reshape(self.num_envs, 4)
        self.x, self.x_dot, self.theta, self.theta_dot = (c.clone() for c in value.unbind(1))
        self.terminated_before = torch.zeros_like(self.terminated_before)

    def draw(self, mask: torch.Tensor | None) -> None:
        # gymnasium: np_random.uniform(-0.05, 0.05, size=(4,)), i.e. low + (high - low) * u
        names = ("x", "x_dot", "theta", "theta_dot")
        if mask is not None and self._cpu:
            # on CPU, draw only for the envs that reset (a few per step): float64 draws dominate otherwise
            idx = mask.nonzero().squeeze(1)
            new = -0.05 + 0.1 * self._uniform(4, len(idx))
            for name, value in zip(names, new, strict=True):
                getattr(self, name)[idx] = value  # in place: no output shares these tensors
            self.terminated_before[idx] = False
            return
        new = -0.05 + 0.1 * self._uniform(4, self.num_envs)
        for name, value in zip(names, new, strict=True):
            setattr(self, name, self._where(mask, value, getattr(self, name)))
        self.terminated_before = self._where(mask, torch.zeros_like(self.terminated_before), self.terminated_before)

    def _cos_sin(self, theta: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if self._cpu:
            a = theta.numpy()
            return torch.from_numpy(np.cos(a)), torch.from_numpy(np.sin(a))
        return torch.cos(theta), torch.sin(theta)

    def transition(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        x, x_dot, theta, theta_dot = self.x, self.x_dot, self.theta, self.theta_dot
        force = torch.where(action == 1, FORCE_MAG, -FORCE_MAG).to(torch.float64)
        costheta, sintheta = self._cos_sin(theta)
        temp = (force + POLEMASS_LENGTH * theta_dot.square() * sintheta) / self._total_mass
        thetaacc = (GRAVITY * sintheta - costheta * temp) / (
            LENGTH * (4.0 / 3.0 - MASSPOLE * costheta.square() / self._total_mass)
        )
        xacc = temp - POLEMASS_LENGTH * thetaacc * costheta / self._total_mass
        self.x = x + TAU * x_dot
        self.x_dot = x_dot + TAU * xacc
        self.theta = theta + TAU * theta_dot
        self.theta_dot = theta_dot + TAU * thetaacc
        terminated = (
            (self.x < -X_THRESHOLD)
            | (self.x > X_THRESHOLD)
            | (self.theta < -THETA_THRESHOLD)
            | (self.theta > THETA_THRESHOLD)
        )
        reward = (~self.terminated_before).to(torch.float32)
        self.terminated_before = self.terminated_before | terminated
        return reward, terminated

    def observation(self) -> torch.Tensor:
        return self.state.to(torch.float32)

    def decoded(self) -> list[torch.Tensor]:
        # the task decodes gymnasium's float32 observation
        return [c.to(torch.float32) for c in (self.x, self.x_dot, self.theta, self.theta_dot)]

    def metric_term(self, reward: torch.Tensor, terminated: torch.Tensor, elapsed: torch.Tensor) -> torch.Tensor:
        return torch.ones(self.num_envs, dtype=torch.float64, device=self.device)
