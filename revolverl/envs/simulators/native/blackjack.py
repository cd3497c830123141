"""Blackjack-v1 batched: gymnasium's rules on an infinite deck, hands kept as sums."""

from __future__ import annotations

from collections.abc import Callable

import torch

from revolverl.envs.simulators.native.base import NativeSim, env_options
from revolverl.tasks.base import Task

# gymnasium's deck: ace (1), 2-9, and four cards worth 10, drawn uniformly with replacement
DECK = (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10, 10)

CardSource = Callable[[torch.Tensor, int], torch.Tensor]


class CardQueue:
    """A card source dealing each env its own fixed sequence: for feeding the same cards to two implementations.

    Args:
        cards: card values (1-10), int64 ``[E, L]``; env ``i`` is dealt ``cards[i, 0]``, ``cards[i, 1]``, ...
    """

    def __init__(self, cards: torch.Tensor):
        self.cards = cards
        self.next = torch.zeros(cards.shape[0], dtype=torch.int64, device=cards.device)

    def __call__(self, mask: torch.Tensor, k: int) -> torch.Tensor:
        if int(self.next.max()) + k > self.cards.shape[1]:
            raise IndexError(f"CardQueue: an env used all its {self.cards.shape[1]} cards")
        idx = self.next.unsqueeze(1) + torch.arange(k, device=self.next.device)
        self.next += k * mask.to(torch.int64)
        return self.cards.gather(1, idx)


class BlackjackSim(NativeSim):
    """Blackjack-v1 with its registered options (``sab=True``: a natural beats a non-natural 21), or
    ``natural``/``sab`` from the task's ``env_kwargs``.

    A hand is its card count, its sum counting aces as 1 and whether it holds an ace:
    that is all gymnasium's rules read (a usable ace counts 11 when that does not bust).

    Attributes:
        card_source: called with a bool ``[E]`` mask of the envs that draw now and a number of
            cards ``k``, returns int64 ``[E, k]`` card values, in the order they are dealt (read
            only where the mask is set). Default: uniform draws from the deck with ``generator``.
    """

    def __init__(self, task: Task, num_envs: int, seed: int, device: torch.device):
        super().__init__(task, num_envs, seed, device)
        options = env_options(task, accepted=("natural", "sab"))
        # as gymnasium: sab (Blackjack-v1's registered default) overrides natural
        self.sab = bool(options.get("sab", False))
        self.natural = bool(options.get("natural", False)) and not self.sab
        self.deck = torch.tensor(DECK, dtype=torch.int64, device=self.device)
        self.card_source: CardSource = self._random_cards
        z = torch.zeros(num_envs, dtype=torch.int64, device=self.device)
        self.player_sum, self.player_cards, self.dealer_sum, self.dealer_cards, self.dealer_card = (
            z.clone() for _ in range(5)
        )
        self.player_ace = torch.zeros(num_envs, dtype=torch.bool, device=self.device)
        self.dealer_ace = self.player_ace.clone()

    def _random_cards(self, mask: torch.Tensor, k: int) -> torch.Tensor:
        idx = torch.randint(len(DECK), (self.num_envs, k), generator=self.generator, device=self.device)
        return self.deck[idx]

    @staticmethod
    def hand_value(total: torch.Tensor, ace: torch.Tensor) -> torch.Tensor:
        """gymnasium's ``sum_hand``: an ace counts 11 when the hand stays at or under 21."""
        return torch.where(ace & (total + 10 <= 21), total + 10, total)

    def _hit(self, mask: torch.Tensor, total: torch.Tensor, count: torch.Tensor, ace: torch.Tensor):
        card = self.card_source(mask, 1).squeeze(1)
        m = mask.to(torch.int64)
        return total + card * m, count + m, ace | (mask & (card == 1))

    def draw(self, mask: torch.Tensor | None) -> None:
        m = torch.ones(self.num_envs, dtype=torch.bool, device=self.device) if mask is None else mask
        # gymnasium deals the dealer's two cards (the first one shows), then the player's two
        c = self.card_source(m, 4)
        ace = c == 1
        two = torch.full_like(self.player_sum, 2)
        self.dealer_card = torch.where(m, c[:, 0], self.dealer_card)
        self.dealer_sum = torch.where(m, c[:, 0] + c[:, 1], self.dealer_sum)
        self.dealer_ace = torch.where(m, ace[:, 0] | ace[:, 1], self.dealer_ace)
        self.dealer_cards = torch.where(m, two, self.dealer_cards)
        self.player_sum = torch.where(m, c[:, 2] + c[:, 3], self.player_sum)
        self.player_ace = torch.where(m, ace[:, 2] | ace[:, 3], self.player_ace)
        self.player_cards = torch.where(m, two, self.player_cards)

    def _natural(self, total: torch.Tensor, count: torch.Tensor, ace: torch.Tensor) -> torch.Tensor:
        # an ace and a ten as the only two cards
        return (count == 2) & ace & (total == 11)

    def transition(self, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        hit = action == 1
        self.player_sum, self.player_cards, self.player_ace = self._hit(
            hit, self.player_sum, self.player_cards, self.player_ace
        )
        player = self.hand_value(self.player_sum, self.player_ace)
        bust = player > 21
        stick = ~hit
        # the dealer draws to 17 in the envs that stick; a few rounds, until no hand needs a card
        need = stick & (self.hand_value(self.dealer_sum, self.dealer_ace) < 17)
        while bool(need.any()):
            self.dealer_sum, self.dealer_cards, self.dealer_ace = self._hit(
                need, self.dealer_sum, self.dealer_cards, self.dealer_ace
            )
            need = need & (self.hand_value(self.dealer_sum, self.dealer_ace) < 17)
        dealer = self.hand_value(self.dealer_sum, self.dealer_ace)
        score_p = torch.where(bust, 0, player)
        score_d = torch.where(dealer > 21, 0, dealer)
        outcome = torch.sign(score_p - score_d).to(torch.float32)
        p_nat = self._natural(self.player_sum, self.player_cards, self.player_ace)
        if self.sab:
            d_nat = self._natural(self.dealer_sum, self.dealer_cards, self.dealer_ace)
            outcome = torch.where(p_nat & ~d_nat, 1.0, outcome)
        elif self.natural:
            outcome = torch.where(p_nat & (outcome == 1.0), 1.5, outcome)
        reward = torch.where(hit, torch.where(bust, -1.0, 0.0), outcome)
        return reward, stick | bust

    def observation(self) -> torch.Tensor:
        # one-hot of each part of the Tuple(Discrete(32), Discrete(11), Discrete(2)) observation
        player, dealer, ace = self._parts()
        out = torch.zeros(self.num_envs, 45, device=self.device)
        # sums over 31 only come from hitting on a finished hand (undefined in gymnasium): kept in range
        idx = torch.stack([player.clamp(max=31), 32 + dealer, 43 + ace.to(torch.int64)], dim=1)
        return out.scatter_(1, idx, 1.0)

    def _parts(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        usable = self.player_ace & (self.player_sum + 10 <= 21)
        return torch.where(usable, self.player_sum + 10, self.player_sum), self.dealer_card, usable

    def decoded(self) -> list[torch.Tensor]:
        return [t.to(torch.float32) for t in self._parts()]

    def metric_term(self, reward: torch.Tensor, terminated: torch.Tensor, elapsed: torch.Tensor) -> torch.Tensor:
        return torch.sign(reward).to(torch.float64)
