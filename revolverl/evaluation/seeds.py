"""Which seeds train and which evaluate: one block of 1000 seeds per top-level ``seed``, in three ranges.

For a top-level ``seed=s`` the block ``[1000 s, 1000 s + 1000)`` splits into

* search: ``1000 s + i`` for ``i < 250`` (:func:`search_seeds`: every program's fitness);
* validation: ``1000 s + 250 + i`` for ``i < 250`` (:func:`validation_seeds`: the final choice
  among the hall of fame, :mod:`revolverl.evaluation.selection`);
* comparison: ``1000 s + 500 + i`` for ``i < 500`` (:func:`comparison_seeds`: what the book reports).

The ranges never meet, whatever the two runs' ``seed`` (a program is never reported on a seed it
was selected or validated on), as long as each asks for at most its range's size. Committed
results use at most 10 search seeds, so the search range's cap of 250 keeps every one of them.

Examples:
    >>> def ranges(s):
    ...     return set(search_seeds(s, SEARCH)), set(validation_seeds(s, VALIDATION)), set(comparison_seeds(s, HALF))
    >>> pairs = [(a, b) for a in range(4) for b in range(4)]
    >>> all(x.isdisjoint(y) for a, b in pairs for i, x in enumerate(ranges(a)) for j, y in enumerate(ranges(b))
    ...     if (a, i) != (b, j))
    True
"""

from __future__ import annotations

from revolverl.runtime.config import check_value

BLOCK = 1000  # seeds per top-level seed
HALF = BLOCK // 2  # the most seeds a comparison may ask for
SEARCH = 250  # the most seeds a search may ask for (fitness.seeds)
VALIDATION = HALF - SEARCH  # the most validation seeds (select.seeds)
POST_OFFSET = 10_000  # F_post's evaluation episodes run on env seeds POST_OFFSET + BLOCK * seed + j


def _check(seed: int, n: int, what: str, most: int) -> None:
    check_value(isinstance(seed, int) and seed >= 0, "seed", seed, "an integer >= 0")
    check_value(1 <= n <= most, what, n, f"an integer in [1, {most}]")


def search_seeds(seed: int, n: int) -> list[int]:
    """The training seeds of every program of an evolve run (``fitness.seeds`` of them).

    Examples:
        >>> search_seeds(2, 3)
        [2000, 2001, 2002]
    """
    _check(seed, n, "fitness.seeds", SEARCH)
    return [BLOCK * seed + i for i in range(n)]


def validation_seeds(seed: int, n: int) -> list[int]:
    """The training seeds of the validation after an evolve run (``select.seeds`` of them).

    Examples:
        >>> validation_seeds(2, 3)
        [2250, 2251, 2252]
    """
    _check(seed, n, "select.seeds", VALIDATION)
    return [BLOCK * seed + SEARCH + i for i in range(n)]


def comparison_seeds(seed: int, n: int) -> list[int]:
    """The training seeds of every reward of a comparison: disjoint from every search's and validation's.

    Examples:
        >>> comparison_seeds(0, 3)
        [500, 501, 502]
        >>> all(set(comparison_seeds(0, 50)).isdisjoint(search_seeds(s, 250)) for s in range(3))
        True
    """
    _check(seed, n, "seeds", HALF)
    return [BLOCK * seed + HALF + i for i in range(n)]


def post_seed(seed: int) -> int:
    """The env seed of the first F_post evaluation episode of a training on ``seed`` (its envs count up)."""
    return POST_OFFSET + BLOCK * seed
