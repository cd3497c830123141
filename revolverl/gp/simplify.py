"""Algebraic simplification of reward programs, for a canonical cache key.

Trees are converted to a nested form: ``(name, (child, ...))`` for primitives,
a ``str`` for a feature, a ``float`` or ``bool`` for a constant. The rewriting
folds constants, sorts the arguments of commutative primitives (``add``, ``mul``,
``and_``, ``or_``, ``eq``; ``gt(a, b)`` becomes ``lt(b, a)``), flattens chains
of ``add``/``mul``/``and_``/``or_``, removes double negation and applies the
identities ``x+0``, ``x-0``, ``x*1``, ``x*0``, ``x/1``, ``x-x``, ``x/x``,
``x==x``, ``x<x``, ``if(True, a, b)``, ``if(c, a, a)`` and their bool twins.

The rules hold for finite values; where overflow would make them differ the
program's result is clamped anyway, and the key only serves caching.
"""

from __future__ import annotations

import math
import operator
from functools import reduce

from deap import gp

from revolverl.gp.primitives import PRIMITIVES

Expr = tuple | str | float | bool

_COMMUTATIVE_FLAT = {"add", "mul", "and_", "or_"}


def to_nested(nodes: list) -> Expr:
    """DEAP prefix nodes to the nested form."""
    stack: list[Expr] = []
    for node in reversed(nodes):
        if isinstance(node, gp.Primitive):
            args = tuple(stack.pop() for _ in range(node.arity))
            stack.append((node.name, args))
        else:
            stack.append(node.value)
    (expr,) = stack
    return expr


def render(expr: Expr) -> str:
    """The nested form in DEAP prefix syntax (binary primitives only)."""
    if isinstance(expr, tuple):
        name, args = expr
        return f"{name}({', '.join(render(a) for a in args)})"
    if isinstance(expr, bool):
        return str(expr)
    if isinstance(expr, float):
        return repr(expr)
    return expr


def _is_const(e: Expr) -> bool:
    return isinstance(e, (bool, float))


def _fold(name: str, args: tuple) -> Expr | None:
    value = PRIMITIVES[name][2](*args)
    if isinstance(value, bool):
        return value
    value = float(value)
    return value if math.isfinite(value) else None


def _flatten(name: str, args: tuple) -> list[Expr]:
    out: list[Expr] = []
    for a in args:
        if isinstance(a, tuple) and a[0] == name:
            out.extend(a[1])
        else:
            out.append(a)
    return out


def _nary(name: str, args: list[Expr]) -> Expr:
    """Flattened commutative operation: fold constants, drop identities, sort, refold."""
    identity = {"add": 0.0, "mul": 1.0, "and_": True, "or_": False}[name]
    consts = sorted((a for a in args if _is_const(a)), key=repr)
    rest = [a for a in args if not _is_const(a)]
    if name in ("and_", "or_"):
        absorbing = not identity
        if absorbing in consts:
            return absorbing
        rest = list(dict.fromkeys(rest))  # x and x -> x
        const = None
    else:
        op = operator.add if name == "add" else operator.mul
        const = reduce(op, consts, identity)
        if not math.isfinite(const):
            const = None
            rest = args  # keep the overflowing constants as they are
        elif name == "mul" and const == 0.0:
            return 0.0
        elif const == identity:
            const = None
    rest = sorted(rest, key=render)
    if const is not None:
        rest = [const, *rest]
    if not rest:
        return identity
    return reduce(lambda a, b: (name, (a, b)), rest)


def simplify(expr: Expr) -> Expr:
    """Simplify the nested form bottom-up (see the module docstring for the rules)."""
    if not isinstance(expr, tuple):
        return expr
    name, args = expr
    args = tuple(simplify(a) for a in args)
    if name in _COMMUTATIVE_FLAT:
        return _nary(name, _flatten(name, args))
    if all(_is_const(a) for a in args):
        folded = _fold(name, args)
        if folded is not None:
            return folded
    if name == "not_":
        (a,) = args
        if isinstance(a, tuple) and a[0] == "not_":
            return a[1][0]
        return (name, args)
    if name in ("if_bool", "if_float"):
        cond, a, b = args
        if isinstance(cond, bool):
            return a if cond else b
        if a == b:
            return a
        if name == "if_bool" and a is True and b is False:
            return cond
        if name == "if_bool" and a is False and b is True:
            return simplify(("not_", (cond,)))
        return (name, args)
    a, b = args
    if name == "sub":
        if a == b:
            return 0.0
        if b == 0.0 and not isinstance(b, bool):
            return a
    elif name == "div":
        if a == b:
            return 1.0  # protected division gives 1 also where both are ~0
        if b == 1.0 and not isinstance(b, bool):
            return a
    elif name == "eq":
        if a == b:
            return True
        return (name, tuple(sorted(args, key=render)))
    elif name == "lt":
        if a == b:
            return False
    elif name == "gt":
        return simplify(("lt", (b, a)))
    return (name, args)
