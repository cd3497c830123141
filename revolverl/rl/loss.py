"""The clipped PPO loss on plain tensors: ``ClipPPOLoss``'s math without the TensorDict machinery.

TorchRL's ``ClipPPOLoss`` builds TensorDicts, looks keys up, computes
diagnostics (ESS, KL, clip fraction) and reduces through ``named_apply`` on
every minibatch; at PPO's minibatch of 64 that overhead, not the arithmetic,
is most of an update's cost on CPU. ``FusedPPOLoss`` computes the same terms
(``loss_objective``, ``loss_critic``, ``loss_entropy``) from the same modules
and distribution; the test suite checks both give the same values and
gradients. ``algo.loss=torchrl`` switches back to ``ClipPPOLoss``.
"""

from __future__ import annotations

import math

import torch

from revolverl.rl.networks import ActorCritic

_EPS = torch.finfo(torch.float).resolution  # ClipPPOLoss's advantage standardisation epsilon


class FusedPPOLoss:
    """Clipped surrogate + L2 value loss (+ entropy bonus), as ``ClipPPOLoss(loss_critic_type="l2")``.

    Args:
        ac: the learner's modules.
        clip_epsilon: PPO clip range.
        entropy_coeff: weight of the entropy bonus (0: no bonus, as ``entropy_bonus=False``).
        critic_coeff: weight of the value loss.
        normalize_advantage: standardise advantages per minibatch.
    """

    def __init__(
        self,
        ac: ActorCritic,
        clip_epsilon: float = 0.2,
        entropy_coeff: float = 0.0,
        critic_coeff: float = 0.5,
        normalize_advantage: bool = True,
    ):
        self.ac = ac
        self.clip = (math.log1p(-clip_epsilon), math.log1p(clip_epsilon))
        self.entropy_coeff, self.critic_coeff = entropy_coeff, critic_coeff
        self.normalize_advantage = normalize_advantage

    def __call__(
        self,
        obs: torch.Tensor,
        action: torch.Tensor,
        old_log_prob: torch.Tensor,
        advantage: torch.Tensor,
        value_target: torch.Tensor,
    ) -> dict[str, torch.Tensor]:
        """Loss terms on a minibatch (``advantage``, ``value_target``: ``[N, 1]``)."""
        return self.on_normalized(self.ac.norm(obs), action, old_log_prob, advantage, value_target)

    def on_normalized(
        self,
        z: torch.Tensor,
        action: torch.Tensor,
        old_log_prob: torch.Tensor,
        advantage: torch.Tensor,
        value_target: torch.Tensor,
    ) -> dict[str, torch.Tensor]:
        """As :meth:`__call__`, from observations already normalised (once per batch, not per minibatch)."""
        if self.normalize_advantage and advantage.numel() > 1:
            advantage = (advantage - advantage.mean()) / advantage.std().clamp_min(_EPS)
        dist = self.ac.dist_normalized(z)
        log_prob = dist.log_prob(action)
        log_weight = (log_prob - old_log_prob).unsqueeze(-1)
        gain1 = log_weight.exp() * advantage
        gain2 = log_weight.clamp(*self.clip).exp() * advantage
        out = {"loss_objective": -torch.minimum(gain1, gain2).mean()}
        if self.entropy_coeff:
            if self.ac.discrete:
                entropy = dist.entropy()
            else:  # TanhNormal has no closed form: one-sample estimate, as ClipPPOLoss
                entropy = -dist.log_prob(dist.rsample())
            out["loss_entropy"] = -self.entropy_coeff * entropy.mean()
        value = self.ac.value_body(z)
        out["loss_critic"] = self.critic_coeff * (value - value_target).pow(2).mean()
        return out
