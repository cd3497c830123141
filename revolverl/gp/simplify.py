"""Algebraic simplification of reward programs, for a canonical cache key.

Trees are converted to a nested form: ``(name, (child, ...))`` for primitives,
a ``str`` for a feature, a ``float`` or ``bool`` for a constant. The rewriting
folds constants, sorts the arguments of commutative primitives (``add``, ``mul``,
``and_``, ``or_``, ``eq``; ``gt(a, b)`` becomes ``lt(b, a)``), flattens chains
of those that return their argument type (``add``/``mul``/``and_``/``or_``),
drops a primitive's identity element (``x+0``, ``x-0``, ``x*1``, ``x/1``, ...;
:attr:`~revolverl.gp.primitives.Primitive.identity`), removes double negation
and applies ``x*0``, ``x-x``, ``x/x``, ``x==x``, ``x<x``, ``if(True, a, b)``,
``if(c, a, a)`` and their bool twins. What a primitive is comes from its record
in :data:`~revolverl.gp.primitives.PRIMITIVES`, so a registered one is folded,
sorted and flattened too.

The rules hold for finite values; where overflow would make them differ the
program's result is clamped anyway, and the key only serves caching.
"""

from __future__ import annotations

import math
from functools import reduce

from deap import gp

from revolverl.gp.primitives import PRIMITIVES, Primitive

Expr = tuple | str | float | bool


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


def _is_value(e: Expr, value: float | bool) -> bool:
    # typed: a bool constant is never taken for the float 0.0 or 1.0
    return type(e) is type(value) and e == value


def _fold(prim: Primitive, args: tuple) -> Expr | None:
    value = prim.output(prim.scalar_fn(*args))
    return value if prim.output is bool or math.isfinite(value) else None


def _flatten(name: str, args: tuple) -> list[Expr]:
    out: list[Expr] = []
    for a in args:
        if isinstance(a, tuple) and a[0] == name:
            out.extend(a[1])
        else:
            out.append(a)
    return out


def _nary(prim: Primitive, args: list[Expr]) -> Expr:
    """Flattened commutative, associative operation: fold constants, drop identities, sort, refold."""
    name, identity = prim.name, prim.identity
    consts = sorted((a for a in args if _is_const(a)), key=repr)
    rest = [a for a in args if not _is_const(a)]
    const = None
    if name in ("and_", "or_"):
        absorbing = not identity
        if absorbing in consts:
            return absorbing
        rest = list(dict.fromkeys(rest))  # x and x -> x
    elif consts:
        const = prim.output(reduce(prim.scalar_fn, consts))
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


# op(x, x) for any x; the protected division gives 1 also where both are ~0
_SAME_ARGS: dict[str, Expr] = {"sub": 0.0, "div": 1.0, "eq": True, "lt": False}


def simplify(expr: Expr) -> Expr:
    """Simplify the nested form bottom-up (see the module docstring for the rules)."""
    if not isinstance(expr, tuple):
        return expr
    name, args = expr
    args = tuple(simplify(a) for a in args)
    prim = PRIMITIVES[name]
    if prim.commutative and prim.output is prim.inputs[0]:
        return _nary(prim, _flatten(name, args))
    if all(_is_const(a) for a in args):
        folded = _fold(prim, args)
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
    if len(args) == 2:
        a, b = args
        if prim.identity is not None and _is_value(b, prim.identity):
            return a
        if a == b and name in _SAME_ARGS:
            return _SAME_ARGS[name]
        if name == "gt":
            return simplify(("lt", (b, a)))
    if prim.commutative:
        args = tuple(sorted(args, key=render))
    return (name, args)
