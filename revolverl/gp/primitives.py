"""The typed primitive set of the paper's Table I, one :class:`Primitive` record per primitive.

Every primitive has two implementations: a scalar Python function (what DEAP
stores in the primitive set and what its own ``gp.compile`` would call) and a
vectorised torch function (what :mod:`revolverl.gp.compile` uses). Both follow
the same semantics, which the test suite checks against each other. The record
also holds what printing, simplification, compilation and sympy export need, so
:func:`register_primitive` adds a primitive to the language from one place.
"""

from __future__ import annotations

import functools
import inspect
import keyword
import operator
import random
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass
from typing import Any

import torch
from deap import gp

from revolverl.gp import vm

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
    return torch.where(b.abs() < DIV_EPS, 1.0, a / b)


def _sympy_div(a, b):
    import sympy as sp  # sympy is an optional heavy import: loaded only when a program is exported

    return sp.Piecewise((sp.Integer(1), sp.Abs(b) < sp.Float(DIV_EPS)), (a / b, True))


def _sympy_if_float(cond, a, b):
    import sympy as sp

    return sp.Piecewise((a, cond), (b, True))


def _sympy(name: str) -> Callable:
    """The sympy constructor ``name``, looked up on the first export, not at import."""

    def build(*args):
        import sympy

        return getattr(sympy, name)(*args)

    return build


@dataclass(frozen=True)
class Primitive:
    """One primitive of the reward language: everything that gives it meaning, in one record.

    Attributes:
        name: how programs spell it (an identifier).
        inputs: the argument types, each ``float`` or ``bool``.
        output: the result type, ``float`` or ``bool``.
        scalar_fn: the function on Python scalars (what DEAP stores; simplification folds
            constants with it); it must return a value for every input, as ``div`` does.
        torch_fn: the batched torch function; it must compute what ``scalar_fn`` does, elementwise.
        infix: a format string over the printed arguments (``"{0} + {1}"``); None prints ``name(a, b)``.
        commutative: a binary primitive over one type whose arguments may be swapped; where it
            also returns that type, chains of it are taken as associative and flattened.
        identity: the constant ``e`` with ``op(x, e) == x`` (also ``op(e, x)`` when commutative),
            for a binary primitive over one type; simplification and compilation drop it.
        inplace_fn: ``torch_fn`` writing into its first argument (``torch.Tensor.add_``), used
            where that argument is a temporary; for a binary primitive returning that argument's type.
        sympy_fn: builds the sympy expression from the arguments' ones; None gives an undefined
            sympy function named ``name``.
        opcode: the Numba register machine's opcode (a constant of :mod:`revolverl.gp.vm`);
            a program using a primitive without one runs on torch.

    Raises:
        ValueError: a bad field, naming it and what is accepted.

    Examples:
        >>> from revolverl.gp import PRIMITIVES
        >>> PRIMITIVES["add"].inputs, PRIMITIVES["add"].infix, PRIMITIVES["add"].identity
        ((<class 'float'>, <class 'float'>), '{0} + {1}', 0.0)
    """

    name: str
    inputs: tuple[type, ...]
    output: type
    scalar_fn: Callable[..., Any]
    torch_fn: Callable[..., torch.Tensor]
    _: KW_ONLY
    infix: str | None = None
    commutative: bool = False
    identity: float | bool | None = None
    inplace_fn: Callable[..., torch.Tensor] | None = None
    sympy_fn: Callable[..., Any] | None = None
    opcode: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "inputs", tuple(self.inputs))  # a list is accepted; the record stays hashable
        problem = self._problem()
        if problem:
            raise ValueError(f"primitive {self.name!r}: {problem}")

    def _problem(self) -> str | None:
        name, ins, n = self.name, self.inputs, len(self.inputs)
        if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
            return "the name must be an identifier that is not a Python keyword"
        if not ins or any(t is not float and t is not bool for t in ins):
            return f"inputs {ins!r} must be one or more of float, bool"
        if self.output is not float and self.output is not bool:
            return f"output {self.output!r} must be float or bool"
        for field in ("scalar_fn", "torch_fn", "inplace_fn", "sympy_fn"):
            fn = getattr(self, field)
            if fn is None and field in ("inplace_fn", "sympy_fn"):
                continue
            if not callable(fn):
                return f"{field}={fn!r} must be callable"
            if not _takes(fn, n):
                return f"{field}={fn!r} does not take {n} arguments"
        if self.infix is not None:
            try:
                self.infix.format(*["x"] * n)
            except (AttributeError, IndexError, KeyError, ValueError):
                return f"infix={self.infix!r} must be a format string over {n} arguments, e.g. '{{0}} + {{1}}'"
        one_type = n == 2 and ins[0] is ins[1]
        if self.commutative and not one_type:
            return f"commutative needs two arguments of one type, got {ins!r}"
        if self.identity is not None and not (one_type and self.output is ins[0] and type(self.identity) is ins[0]):
            return (
                f"identity={self.identity!r} needs two arguments and a result of one type, and a constant of that "
                f"type; got {ins!r} -> {self.output!r}"
            )
        if self.inplace_fn is not None and not (n == 2 and self.output is ins[0]):
            return f"inplace_fn needs two arguments, the first of the result's type, got {ins!r} -> {self.output!r}"
        if self.opcode is not None and (type(self.opcode) is not int or not 0 <= self.opcode < vm.N_OPCODES):
            return f"opcode={self.opcode!r} must be None or one of the constants of revolverl.gp.vm"
        return None


def _takes(fn: Callable, n: int) -> bool:
    """Whether ``fn`` accepts ``n`` positional arguments (True where Python cannot tell, as for builtins)."""
    try:
        inspect.signature(fn).bind(*range(n))
    except ValueError:  # no signature to read (torch and C builtins): not checked
        return True
    except TypeError:
        return False
    return True


F, B = float, bool  # short, for the table
#: The registry of primitives, name to record: the paper's Table I, plus any :func:`register_primitive` added.
PRIMITIVES: dict[str, Primitive] = {
    p.name: p
    for p in [
        Primitive("add", (F, F), F, operator.add, torch.add, infix="{0} + {1}", commutative=True, identity=0.0,
                  inplace_fn=torch.Tensor.add_, sympy_fn=operator.add, opcode=vm.F_ADD),
        Primitive("sub", (F, F), F, operator.sub, torch.sub, infix="{0} - {1}", identity=0.0,
                  inplace_fn=torch.Tensor.sub_, sympy_fn=operator.sub, opcode=vm.F_SUB),
        Primitive("mul", (F, F), F, operator.mul, torch.mul, infix="{0} * {1}", commutative=True, identity=1.0,
                  inplace_fn=torch.Tensor.mul_, sympy_fn=operator.mul, opcode=vm.F_MUL),
        Primitive("div", (F, F), F, protected_div, _torch_div, infix="{0} / {1}", identity=1.0,
                  sympy_fn=_sympy_div, opcode=vm.F_DIV),
        Primitive("and_", (B, B), B, operator.and_, torch.logical_and, infix="{0} and {1}", commutative=True,
                  identity=True, sympy_fn=_sympy("And"), opcode=vm.B_AND),
        Primitive("or_", (B, B), B, operator.or_, torch.logical_or, infix="{0} or {1}", commutative=True,
                  identity=False, sympy_fn=_sympy("Or"), opcode=vm.B_OR),
        Primitive("not_", (B,), B, operator.not_, torch.logical_not, infix="not {0}", sympy_fn=_sympy("Not"),
                  opcode=vm.B_NOT),
        Primitive("eq", (F, F), B, operator.eq, torch.eq, infix="{0} == {1}", commutative=True,
                  sympy_fn=_sympy("Eq"), opcode=vm.B_EQ),
        Primitive("lt", (F, F), B, operator.lt, torch.lt, infix="{0} < {1}", sympy_fn=_sympy("StrictLessThan"),
                  opcode=vm.B_LT),
        Primitive("gt", (F, F), B, operator.gt, torch.gt, infix="{0} > {1}", sympy_fn=_sympy("StrictGreaterThan"),
                  opcode=vm.B_GT),
        Primitive("if_bool", (B, B, B), B, if_then_else, torch.where, infix="{1} if {0} else {2}",
                  sympy_fn=_sympy("ITE"), opcode=vm.B_SEL),
        Primitive("if_float", (B, F, F), F, if_then_else, torch.where, infix="{1} if {0} else {2}",
                  sympy_fn=_sympy_if_float, opcode=vm.F_SEL),
    ]
}  # fmt: skip
del F, B
TABLE_I = frozenset(PRIMITIVES)  # the built-ins: they stay registered
_TERMINAL_NAMES = frozenset({"True", "False", "const"})  # "const" names the ephemeral constant
_TYPE_NAMES = {"float": float, "bool": bool}


def register_primitive(primitive: Primitive) -> Primitive:
    """Add a primitive to the language, for every program built after this call.

    The primitive set, the parser, printing, simplification, compilation and sympy export
    all read the registry. A primitive without an ``opcode`` runs on torch. Evaluation
    workers of the ``processes`` and ``ray`` backends import RevolveRL afresh: register
    from a module that they import too (or use the ``serial`` backend).

    Args:
        primitive: its record; the name must not be taken.

    Returns:
        ``primitive``.

    Raises:
        ValueError: not a :class:`Primitive`, or its name is taken.

    Examples:
        >>> import torch
        >>> from revolverl.gp import Primitive, RewardProgram, register_primitive, unregister_primitive
        >>> _ = register_primitive(Primitive("maximum", (float, float), float, max, torch.maximum, commutative=True))
        >>> p = RewardProgram.from_string("maximum(x, 0.0)", {"x": float})
        >>> p({"x": torch.tensor([-1.0, 2.0])}).tolist(), p.canonical
        ([0.0, 2.0], 'maximum(0.0, x)')
        >>> _ = unregister_primitive("maximum")
    """
    if not isinstance(primitive, Primitive):
        raise ValueError(f"register_primitive takes a Primitive, got {primitive!r}")
    if primitive.name in PRIMITIVES or primitive.name in _TERMINAL_NAMES:
        taken = sorted(PRIMITIVES.keys() | _TERMINAL_NAMES)
        raise ValueError(f"primitive name {primitive.name!r} is taken; names in use: {taken}")
    PRIMITIVES[primitive.name] = primitive
    _cached_pset.cache_clear()  # a cached primitive set would miss it
    return primitive


def unregister_primitive(name: str) -> Primitive:
    """Remove a primitive that :func:`register_primitive` added, and return it.

    Raises:
        ValueError: ``name`` is one of Table I or not registered.
    """
    if name in TABLE_I:
        raise ValueError(f"primitive {name!r} is one of the paper's Table I and stays")
    if name not in PRIMITIVES:
        raise ValueError(f"no primitive {name!r}; registered ones: {sorted(PRIMITIVES.keys() - TABLE_I)}")
    _cached_pset.cache_clear()
    return PRIMITIVES.pop(name)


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
    reserved = PRIMITIVES.keys() | _TERMINAL_NAMES
    for name, typ in features.items():
        if name in reserved:
            raise ValueError(
                f"feature name {name!r} clashes with a primitive or constant; reserved names: {sorted(reserved)}"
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
    for p in PRIMITIVES.values():
        pset.addPrimitive(p.scalar_fn, list(p.inputs), p.output, name=p.name)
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
        The DEAP primitive set (cached: equal arguments give the same object while the
        registry is unchanged).
    """
    low, high = (float(v) for v in const_range)
    if not low <= high:
        raise ValueError(f"const_range {const_range!r} must be (low, high) with low <= high")
    norm = normalize_features(features)
    return _cached_pset(tuple(norm.items()), (low, high))
