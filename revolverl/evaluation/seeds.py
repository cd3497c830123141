"""Which seeds train and which evaluate: one block of 1000 seeds per top-level ``seed``, split in two halves.

An evolve run with ``seed=s`` trains every program on ``1000 s + i`` for ``i < fitness.seeds``:
the first half of block ``s``. A comparison with ``seed=s`` trains each reward on
``1000 s + 500 + i``: the second half. The two sets never meet, whatever the two runs' ``seed``
(a program is never compared on a seed it was selected on), as long as both ask for at most
:data:`HALF` seeds (the paper: 10 and 50).
"""

from __future__ import annotations

BLOCK = 1000  # seeds per top-level seed
HALF = BLOCK // 2  # the most seeds a search (or a comparison) may ask for
POST_OFFSET = 10_000  # F_post's evaluation episodes run on env seeds POST_OFFSET + BLOCK * seed + j


def _check(seed: int, n: int, what: str) -> None:
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed={seed!r} is invalid: must be an integer >= 0")
    if not 1 <= n <= HALF:
        raise ValueError(f"{what}={n!r} is invalid: must be an integer in [1, {HALF}]")


def search_seeds(seed: int, n: int) -> list[int]:
    """The training seeds of every program of an evolve run (``fitness.seeds`` of them).

    Examples:
        >>> search_seeds(2, 3)
        [2000, 2001, 2002]
    """
    _check(seed, n, "fitness.seeds")
    return [BLOCK * seed + i for i in range(n)]


def comparison_seeds(seed: int, n: int) -> list[int]:
    """The training seeds of every reward of a comparison: disjoint from every :func:`search_seeds`.

    Examples:
        >>> comparison_seeds(0, 3)
        [500, 501, 502]
        >>> all(set(comparison_seeds(0, 50)).isdisjoint(search_seeds(s, 500)) for s in range(3))
        True
    """
    _check(seed, n, "seeds")
    return [BLOCK * seed + HALF + i for i in range(n)]


def post_seed(seed: int) -> int:
    """The env seed of the first F_post evaluation episode of a training on ``seed`` (its envs count up)."""
    return POST_OFFSET + BLOCK * seed
