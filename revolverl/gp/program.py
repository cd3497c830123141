"""``RewardProgram``: one typed reward tree with its feature schema."""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from deap import gp

from revolverl.gp import simplify as _simp
from revolverl.gp.compile import CompiledProgram
from revolverl.gp.parse import parse
from revolverl.gp.primitives import (
    DEFAULT_CONST_RANGE,
    PRIMITIVES,
    Features,
    make_pset,
    normalize_features,
    type_name,
)
from revolverl.runtime.files import atomic_write_text

FORMAT = "revolverl.reward_program"
FORMAT_VERSION = 1


class RewardProgram:
    """A reward program: a DEAP tree over named float/bool features, returning a float.

    Args:
        tree: the DEAP tree (or list of nodes in prefix order), typed over ``make_pset(features)``.
        features: feature schema, name to ``float``/``bool``.
        metadata: free data kept with the program (fitness, task, run, ...).
    """

    def __init__(self, tree: list, features: Mapping[str, type | str], metadata: Mapping[str, Any] | None = None):
        self.features: Features = normalize_features(features)
        self.tree = tree if isinstance(tree, gp.PrimitiveTree) else gp.PrimitiveTree(tree)
        self.metadata: dict[str, Any] = dict(metadata or {})
        self._compiled: CompiledProgram | None = None

    # ----- construction and printing -----
    @classmethod
    def from_string(
        cls,
        text: str,
        features: Mapping[str, type | str],
        const_range: tuple[float, float] = DEFAULT_CONST_RANGE,
        metadata: Mapping[str, Any] | None = None,
    ) -> RewardProgram:
        """Parse DEAP prefix syntax, e.g. ``add(x_velocity, mul(-0.5, ctrl_0))``.

        Raises:
            ValueError: a bad token, an unknown name or a type error, naming the token
                and the names accepted there.
        """
        pset = make_pset(features, const_range)
        return cls(parse(text, pset), features, metadata)

    def __str__(self) -> str:
        return str(self.tree)

    def __repr__(self) -> str:
        return f"RewardProgram({str(self)!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RewardProgram) and str(self) == str(other) and self.features == other.features

    def __hash__(self) -> int:
        return hash(str(self))

    @property
    def height(self) -> int:
        """Height of the tree (a single terminal has height 0)."""
        return self.tree.height

    def __len__(self) -> int:
        return len(self.tree)

    def nested(self) -> _simp.Expr:
        """The tree as nested tuples ``(name, (args...))``, features as str, constants as values."""
        return _simp.to_nested(list(self.tree))

    def to_infix(self) -> str:
        """A human-readable infix formula; ``/`` is the protected division.

        A primitive without an infix form prints as a call, ``name(a, b)``.
        """

        def walk(e) -> str:
            if not isinstance(e, tuple):
                return _simp.render(e)
            name, args = e
            parts = [walk(a) for a in args]
            infix = PRIMITIVES[name].infix
            return f"({infix.format(*parts)})" if infix else f"{name}({', '.join(parts)})"

        text = walk(self.nested())
        return text[1:-1] if text.startswith("(") and text.endswith(")") and _balanced(text[1:-1]) else text

    def to_sympy(self):
        """The program as a sympy expression (``Piecewise`` for if-then-else and protected division).

        A primitive without a sympy form becomes an undefined sympy function of its name.
        """
        import sympy as sp  # an optional heavy import, only for export
        from sympy.logic.boolalg import BooleanFunction

        symbols = {
            name: (sp.Symbol(name, real=True) if typ is float else sp.Symbol(name))
            for name, typ in self.features.items()
        }

        undefined: dict[str, Any] = {}  # sympy functions of the primitives without a sympy form

        def walk(e):
            if isinstance(e, bool):
                return sp.true if e else sp.false
            if isinstance(e, float):
                return sp.Float(e) if not e.is_integer() else sp.Integer(int(e))
            if isinstance(e, str):
                return symbols[e]
            name, args = e
            prim = PRIMITIVES[name]
            if prim.sympy_fn is not None:
                return prim.sympy_fn(*(walk(x) for x in args))
            if name not in undefined:  # a bool result must be a sympy Boolean to stand in a condition
                undefined[name] = sp.Function(name) if prim.output is float else type(name, (BooleanFunction,), {})
            return undefined[name](*(walk(x) for x in args))

        return walk(self.nested())

    def to_latex(self) -> str:
        """LaTeX of :meth:`to_sympy`."""
        import sympy as sp

        expr = self.to_sympy()
        names = {s: r"\mathrm{" + s.name.replace("_", r"\_") + "}" for s in expr.free_symbols}
        return sp.latex(expr, symbol_names=names)

    # ----- canonical form -----
    def simplified(self) -> RewardProgram:
        """An equivalent program after constant folding, sorting and identities."""
        text = _simp.render(_simp.simplify(self.nested()))
        return RewardProgram.from_string(text, self.features, metadata=self.metadata)

    @property
    def canonical(self) -> str:
        """Prefix text of the simplified program."""
        return _simp.render(_simp.simplify(self.nested()))

    @property
    def key(self) -> str:
        """Canonical cache key: equal for programs equal up to the simplification rules."""
        return hashlib.sha256(self.canonical.encode()).hexdigest()[:16]

    # ----- evaluation -----
    def __getstate__(self) -> dict[str, Any]:
        # the compiled kernel holds a lock and device buffers: a copy compiles its own
        return {**self.__dict__, "_compiled": None}

    def _kernel(self) -> CompiledProgram:
        if self._compiled is None:
            self._compiled = CompiledProgram(list(self.tree), self.features)
        return self._compiled

    def __call__(self, inputs: Mapping[str, torch.Tensor], **kwargs) -> torch.Tensor:
        """Evaluate on a batch: ``{feature: [*B] or [*B, 1]}`` to a float32 ``[*B]`` tensor.

        Keyword arguments go to :meth:`CompiledProgram.__call__` (``dtype``, ``batch_shape``).
        """
        return self._kernel()(inputs, **kwargs)

    def on_numpy(self, inputs: Mapping[str, np.ndarray], n: int = 1) -> np.ndarray:
        """Evaluate on numpy arrays ``{feature: [n]}`` to float32 ``[n]``: one env's lean path
        (:meth:`CompiledProgram.on_numpy`), the same values as a call on tensors.

        Examples:
            >>> import numpy as np
            >>> p = RewardProgram.from_string("mul(x, 2.0)", {"x": float})
            >>> p.on_numpy({"x": np.array([1.5], dtype=np.float32)}).tolist()
            [3.0]
        """
        return self._kernel().on_numpy(inputs, n)

    @property
    def used_features(self) -> list[str]:
        """Names of the features the program reads."""
        return sorted({n.value for n in self.tree if isinstance(n, gp.Terminal) and isinstance(n.value, str)})

    # ----- storage -----
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (format, version, features, expression, infix, metadata)."""
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "features": {n: type_name(t) for n, t in self.features.items()},
            "expression": str(self),
            "infix": self.to_infix(),
            "metadata": self.metadata,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "data") -> RewardProgram:
        """Inverse of :meth:`to_dict`; never executes anything from ``data``."""
        if not isinstance(data, Mapping) or data.get("format") != FORMAT:
            raise ValueError(f"{source} is not a RevolveRL reward program (expected 'format': {FORMAT!r})")
        if data.get("version") != FORMAT_VERSION:
            raise ValueError(
                f"{source} has format version {data.get('version')!r}; this RevolveRL reads version {FORMAT_VERSION}"
            )
        features, expression = data.get("features"), data.get("expression")
        if not isinstance(features, Mapping) or not isinstance(expression, str):
            raise ValueError(f"{source} needs 'features' (a mapping) and 'expression' (a string)")
        metadata = data.get("metadata") or {}
        if not isinstance(metadata, Mapping):
            raise ValueError(f"{source}: 'metadata' must be a mapping")
        try:
            return cls.from_string(expression, features, metadata=metadata)
        except ValueError as err:
            raise ValueError(f"{source}: {err}") from None

    def save(self, path: str | os.PathLike, **metadata: Any) -> Path:
        """Write the program as JSON (atomically); ``metadata`` is merged into :attr:`metadata`."""
        self.metadata.update(metadata)
        text = json.dumps(self.to_dict(), indent=2, default=_json_default)
        atomic_write_text(path, text + "\n")
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike) -> RewardProgram:
        """Read a program written by :meth:`save`.

        Raises:
            ValueError: the file is missing, not JSON, or not a valid program.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"reward file {str(path)!r} does not exist")
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ValueError(f"reward file {str(path)!r} is not valid JSON: {err}") from None
        return cls.from_dict(data, source=f"reward file {str(path)!r}")


def _balanced(text: str) -> bool:
    depth = 0
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if depth < 0:
            return False
    return depth == 0


def _json_default(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if hasattr(obj, "item"):
        return obj.item()
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return str(obj)
