"""Tree generation and variation: half-and-half, subtree crossover and mutation.

Every typed schema has terminals and primitives of both types (``True``/``False``
and the ephemeral constant are always there, and Table I has primitives
returning each type), so DEAP's typed generators never run out of choices.
"""

from __future__ import annotations

import operator
import random
from dataclasses import dataclass

from deap import base, gp, tools


class FitnessMax(base.Fitness):
    """A single maximised fitness value."""

    weights = (1.0,)


class Individual(gp.PrimitiveTree):
    """A DEAP tree with a fitness, defined at module level so that it pickles."""

    def __init__(self, content):
        super().__init__(content)
        self.fitness = FitnessMax()


@dataclass(frozen=True)
class GPConfig:
    """Tree-shape settings (``conf/gp``).

    Attributes:
        min_height: minimum height of initial trees.
        max_height: maximum height of initial trees.
        mut_min_height: minimum height of a subtree grown by mutation.
        mut_max_height: maximum height of a subtree grown by mutation.
        max_tree_height: static height limit on crossover and mutation (Koza's 17).
        const_range: range of ephemeral float constants.
    """

    min_height: int = 1
    max_height: int = 4
    mut_min_height: int = 0
    mut_max_height: int = 2
    max_tree_height: int = 17
    const_range: tuple[float, float] = (-1.0, 1.0)

    def __post_init__(self):
        if not 0 <= self.min_height <= self.max_height:
            raise ValueError(
                f"gp heights min_height={self.min_height}, max_height={self.max_height}: need 0 <= min <= max"
            )
        if not 0 <= self.mut_min_height <= self.mut_max_height:
            raise ValueError(f"gp mutation heights {self.mut_min_height}..{self.mut_max_height}: need 0 <= min <= max")
        if self.max_tree_height < self.max_height:
            raise ValueError(f"gp.max_tree_height={self.max_tree_height} is below gp.max_height={self.max_height}")


def make_toolbox(pset: gp.PrimitiveSetTyped, cfg: GPConfig = GPConfig()) -> base.Toolbox:
    """A DEAP toolbox with ``expr``, ``individual``, ``population``, ``mate`` and ``mutate``.

    ``mate`` is single-point subtree crossover and ``mutate`` replaces a random
    subtree with a new one; both keep trees within ``cfg.max_tree_height``
    (an offspring over the limit is replaced by its parent). Randomness comes
    from Python's ``random`` module, as everywhere in DEAP: seed it for
    reproducible runs.
    """
    tb = base.Toolbox()
    tb.register("expr", gp.genHalfAndHalf, pset=pset, min_=cfg.min_height, max_=cfg.max_height)
    tb.register("individual", tools.initIterate, Individual, tb.expr)
    tb.register("population", tools.initRepeat, list, tb.individual)
    tb.register("expr_mut", gp.genFull, min_=cfg.mut_min_height, max_=cfg.mut_max_height)
    tb.register("mate", gp.cxOnePoint)
    tb.register("mutate", gp.mutUniform, expr=tb.expr_mut, pset=pset)
    limit = gp.staticLimit(key=operator.attrgetter("height"), max_value=cfg.max_tree_height)
    tb.decorate("mate", limit)
    tb.decorate("mutate", limit)
    return tb


def seed_everything(seed: int) -> None:
    """Seed Python's ``random`` (DEAP), NumPy and torch."""
    import numpy as np
    import torch

    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
