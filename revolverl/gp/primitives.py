"""The typed primitive set of the paper's Table I.

Every primitive has two implementations: a scalar Python function (what DEAP
stores in the primitive set and what its own ``gp.compile`` would call) and a
vectorised torch function (what :mod:`revolverl.gp.compile` uses). Both follow
the same semantics, which the test suite checks against each other.
"""

from __future__ import annotations

import functools
import keyword
import operator
import random
from collections.abc import Callable, Mapping

import torch
from deap import gp

#: Denominators with a magnitude below this make ``div`` return 1.0.
DIV_EPS = 1e-6
#: Rewards are made finite: NaN -> 0, and values are clamped to [-REWARD_BOUND, REWARD_BOUND].
REWARD_BOUND = 1e6
#: Default range of ephemeral float constants.
DEFAULT_CONST_RANGE = (-1.0, 1.0)

Features = dict[str, type]


def protected_div(a: float, b: float) -> float:
    """``a / b``, or 1.0 where ``|b| < DIV_EPS`` (the protected division of GP)."""
    return 1.0 if abs(b) < DIV_EPS else a / b


def if_then_else(cond: bool, a, b):
    """``a`` if ``cond`` else ``b`` (used for both the bool and the float variant)."""
    return a if cond else b


def uniform_constant(low: float, high: float) -> float:
    """An ephemeral constant drawn uniformly from ``[low, high]``, rounded to 4 digits.

    Rounding keeps printed programs short; it is a module-level function so that
    trees and primitive sets pickle (``functools.partial`` over it, never a lambda).
    """
    return round(random.uniform(low, high), 4)


def _torch_div(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return torch.where(b.abs() < DIV_EPS, torch.ones_like(a), a / b)


# name: (input types, output type, scalar function, torch function)
PRIMITIVES: dict[str, tuple[tuple[type, ...], type, Callable, Callable]] = {
    "add": ((float, float), float, operator.add, torch.add),
    "sub": ((float, float), float, operator.sub, torch.sub),
    "mul": ((float, float), float, operator.mul, torch.mul),
    "div": ((float, float), float, protected_div, _torch_div),
    "and_": ((bool, bool), bool, operator.and_, torch.logical_and),
    "or_": ((bool, bool), bool, operator.or_, torch.logical_or),
    "not_": ((bool,), bool, operator.not_, torch.logical_not),
    "eq": ((float, float), bool, operator.eq, torch.eq),
    "lt": ((float, float), bool, operator.lt, torch.lt),
    "gt": ((float, float), bool, operator.gt, torch.gt),
    "if_bool": ((bool, bool, bool), bool, if_then_else, torch.where),
    "if_float": ((bool, float, float), float, if_then_else, torch.where),
}

_TYPE_NAMES = {"float": float, "bool": bool}
RESERVED_NAMES = frozenset(PRIMITIVES) | {"True", "False"}


def normalize_features(features: Mapping[str, type | str]) -> Features:
    """Check a feature schema and return it as ``{name: float | bool}``.

    Args:
        features: mapping of feature name to ``float``/``bool`` (or the strings
            ``"float"``/``"bool"``).

    Raises:
        ValueError: a name is not an identifier or clashes with a primitive, or a
            type is neither float nor bool.
    """
    out: Features = {}
    for name, typ in features.items():
        if name in RESERVED_NAMES:
            raise ValueError(
                f"feature name {name!r} clashes with a primitive or constant; reserved names: {sorted(RESERVED_NAMES)}"
            )
        if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
            raise ValueError(f"feature name {name!r} is not a valid identifier")
        if isinstance(typ, str):
            typ = _TYPE_NAMES.get(typ, typ)
        if typ is not float and typ is not bool:
            raise ValueError(f"feature {name!r} has type {typ!r}; accepted types: float, bool")
        out[name] = typ
    return out


def type_name(typ: type) -> str:
    """``"float"`` or ``"bool"``."""
    return typ.__name__


@functools.lru_cache(maxsize=64)
def _cached_pset(items: tuple[tuple[str, type], ...], const_range: tuple[float, float]):
    features = dict(items)
    pset = gp.PrimitiveSetTyped("reward", list(features.values()), float)
    pset.renameArguments(**{f"ARG{i}": name for i, name in enumerate(features)})
    for name, (ins, out, scalar_fn, _) in PRIMITIVES.items():
        pset.addPrimitive(scalar_fn, list(ins), out, name=name)
    pset.addTerminal(True, bool)
    pset.addTerminal(False, bool)
    low, high = const_range
    pset.addEphemeralConstant("const", functools.partial(uniform_constant, low, high), float)
    return pset


def make_pset(
    features: Mapping[str, type | str],
    const_range: tuple[float, float] = DEFAULT_CONST_RANGE,
) -> gp.PrimitiveSetTyped:
    """Build the strongly typed primitive set of the paper's Table I.

    The program takes every feature as a typed argument named after it and
    returns a float. Terminals are the features, ``True``/``False`` and ephemeral
    float constants drawn from ``const_range``.

    Args:
        features: feature schema, name to ``float``/``bool``.
        const_range: ``(low, high)`` of the ephemeral constants.

    Returns:
        The DEAP primitive set (cached: equal arguments give the same object).
    """
    low, high = (float(v) for v in const_range)
    if not low <= high:
        raise ValueError(f"const_range {const_range!r} must be (low, high) with low <= high")
    norm = normalize_features(features)
    return _cached_pset(tuple(norm.items()), (low, high))
