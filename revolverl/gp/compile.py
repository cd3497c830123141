"""Compile a typed DEAP tree into one vectorised torch function.

The tree is flattened into a postfix plan of torch operations; calling the
compiled program walks that plan once per *batch* (never per sample), with
``torch.where`` for if-then-else and torch logic for bools. No ``eval``/``exec``
is involved, so tree height is not limited by Python's parser as with DEAP's
``gp.compile``.

Plans are built per (device, dtype) and only use rewrites that give the same
values as evaluating every node: sub-trees without features are computed once
(in the target dtype, with the same torch ops), ``if`` with a constant
condition keeps one branch, ``x+0``, ``x-0``, ``x*1``, ``x/1``, ``and_(True, x)``,
``or_(False, x)``, ``not_(not_(x))`` and ``if(c, x, x)`` drop the no-op node,
and a protected division by a constant needs no mask. Intermediate results
are updated in place where the operand is a temporary.

On CPU (``backend="auto"``) the plan is assembled for the Numba register
machine of :mod:`revolverl.gp.vm`: the same IEEE float32/float64 operations,
without torch's per-call dispatch cost, which dominates at the batch sizes of
RL rollouts (``bench/bench_compile.py`` measures it). On any other device, with
``backend="torch"``, or for a program using a primitive without a VM opcode,
the plan runs on torch ops.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from deap import gp

from revolverl.gp.plan import CONST as _CONST
from revolverl.gp.plan import DIV_BY_CONST as _DIV_BY_CONST
from revolverl.gp.plan import FEATURE as _FEATURE
from revolverl.gp.plan import OP as _OP
from revolverl.gp.primitives import DIV_EPS, PRIMITIVES, REWARD_BOUND, Features
from revolverl.gp.simplify import Expr, to_nested
from revolverl.gp.vm import Assembly
from revolverl.runtime.registry import Registry

KERNELS: Registry[str] = Registry("backend")  # how a compiled program runs (``backend=``): name -> where
KERNELS.register("auto", "the Numba register machine on CPU inputs where every primitive has an opcode, else torch ops")
KERNELS.register("torch", "torch ops, on any device")
KERNELS.register("numba", "the Numba register machine, CPU inputs and primitives with an opcode only")
_NP_DTYPES = {torch.float32: "float32", torch.float64: "float64"}


def make_finite(x: torch.Tensor) -> torch.Tensor:
    """NaN to 0, ±inf and large values clamped to ±``REWARD_BOUND`` (returns a new tensor)."""
    return torch.nan_to_num(x, nan=0.0, posinf=REWARD_BOUND, neginf=-REWARD_BOUND).clamp_(-REWARD_BOUND, REWARD_BOUND)


def _squeeze(t: torch.Tensor) -> torch.Tensor:
    # [*B, 1] -> [*B]; a 1-d tensor is taken as [*B] already.
    shape = t.shape
    return t.squeeze(-1) if len(shape) >= 2 and shape[-1] == 1 else t


class _PlanBuilder:
    """Builds the postfix plan of one tree for one (device, dtype)."""

    def __init__(self, device: torch.device, dtype: torch.dtype):
        self.device, self.dtype = device, dtype
        self.plan: list[tuple] = []
        self._const: dict[int, torch.Tensor | None] = {}

    def tensor(self, value: bool | float) -> torch.Tensor:
        dtype = torch.bool if isinstance(value, bool) else self.dtype
        return torch.tensor(value, dtype=dtype, device=self.device)

    def const(self, e: Expr) -> torch.Tensor | None:
        """The value of ``e`` if it does not depend on the features, else None."""
        k = id(e)
        if k not in self._const:
            self._const[k] = self._const_uncached(e)
        return self._const[k]

    def _const_uncached(self, e: Expr) -> torch.Tensor | None:
        if isinstance(e, str):
            return None
        if not isinstance(e, tuple):
            return self.tensor(e)
        name, args = e
        if name in ("if_bool", "if_float"):
            c = self.const(args[0])
            if c is None:  # if(c, k, k) is the constant k
                return self.const(args[1]) if args[1] == args[2] else None
            return self.const(args[1] if bool(c) else args[2])
        values = [self.const(a) for a in args]
        if name in ("and_", "or_"):
            absorbing = name == "or_"
            if any(v is not None and bool(v) is absorbing for v in values):
                return self.tensor(absorbing)
        if name == "div" and values[1] is not None and bool(values[1].abs() < DIV_EPS):
            return self.tensor(1.0)
        if any(v is None for v in values):
            return None
        return PRIMITIVES[name].torch_fn(*values)

    def emit(self, e: Expr) -> None:
        c = self.const(e)
        if c is not None:
            self.plan.append((_CONST, c, 0))
            return
        if isinstance(e, str):
            self.plan.append((_FEATURE, e, 0))
            return
        name, args = e
        prim = PRIMITIVES[name]
        if name in ("if_bool", "if_float"):
            cond = self.const(args[0])
            if cond is not None:
                return self.emit(args[1] if bool(cond) else args[2])
            if args[1] == args[2]:
                return self.emit(args[1])
        elif name == "not_" and isinstance(args[0], tuple) and args[0][0] == "not_":
            return self.emit(args[0][1][0])
        if prim.identity is not None:  # x+0, x-0, x*1, x/1, and_(True, x), or_(False, x): exactly x
            for side in (0, 1) if prim.commutative else (1,):
                v = self.const(args[side])
                if v is not None and bool(v == prim.identity):
                    return self.emit(args[1 - side])
        if name == "div":
            d = self.const(args[1])
            if d is not None:  # not near 0 (const() folded that case): no mask needed
                self.emit(args[0])
                self.plan.append((_DIV_BY_CONST, d, 1))
                return
        for a in args:
            self.emit(a)
        self.plan.append((_OP, prim, len(args)))


class CompiledProgram:
    """A tree turned into postfix plans of torch operations (and, on CPU, register-machine code).

    Args:
        nodes: the tree's DEAP nodes in prefix order.
        features: the program's feature schema.
    """

    def __init__(self, nodes: list, features: Features):
        self.features = features
        self.expr = to_nested(nodes)
        self.used = sorted({n.value for n in nodes if isinstance(n, gp.Terminal) and isinstance(n.value, str)})
        #: primitives of the program without a VM opcode: while any is used, the program runs on torch
        self.torch_only = sorted(
            {n.name for n in nodes if isinstance(n, gp.Primitive) and PRIMITIVES[n.name].opcode is None}
        )
        self._plans: dict[tuple[torch.device, torch.dtype], list[tuple]] = {}
        self._assembly: dict[torch.dtype, Assembly] = {}

    def plan(self, device: torch.device, dtype: torch.dtype) -> list[tuple]:
        """The postfix plan for ``device`` and ``dtype`` (built once, then cached)."""
        key = (device, dtype)
        if key not in self._plans:
            builder = _PlanBuilder(device, dtype)
            builder.emit(self.expr)
            self._plans[key] = builder.plan
        return self._plans[key]

    def __call__(
        self,
        inputs: Mapping[str, torch.Tensor],
        *,
        dtype: torch.dtype = torch.float32,
        batch_shape: torch.Size | tuple[int, ...] | None = None,
        backend: str = "auto",
    ) -> torch.Tensor:
        """Evaluate on a batch.

        Args:
            inputs: feature name to tensor of shape ``[*B]`` or ``[*B, 1]``; every
                feature the program uses must be present, others are ignored
                except for the batch shape.
            dtype: floating dtype the arithmetic runs in (float32 or float64).
            batch_shape: the batch shape when ``inputs`` is empty.
            backend: ``"auto"`` (the Numba register machine on CPU, torch elsewhere or where a
                primitive has no VM opcode), ``"torch"`` or ``"numba"`` (CPU and VM primitives only).

        Returns:
            float32 tensor of shape ``[*B]``, finite, on the device of the inputs.
        """
        if batch_shape is None and (backend == "auto" or backend == "numba"):
            fast = self._call_numba_fast(inputs, dtype)
            if fast is not None:
                return fast
        KERNELS.get(backend)  # an unknown name: one error listing the accepted ones
        if dtype not in _NP_DTYPES:
            raise ValueError(f"dtype {dtype} is not supported; accepted: torch.float32, torch.float64")
        values = {}
        for name in self.used:
            t = inputs.get(name)
            if t is None:
                missing = [n for n in self.used if n not in inputs]
                raise ValueError(f"missing features {missing}; the program uses {self.used}, got {sorted(inputs)}")
            t = _squeeze(t if isinstance(t, torch.Tensor) else torch.as_tensor(t))
            if self.features[name] is bool:
                values[name] = t if t.dtype is torch.bool else t != 0
            else:
                values[name] = t if t.dtype is dtype else t.to(dtype)
        if batch_shape is None:
            source = values or {k: _squeeze(torch.as_tensor(v)) for k, v in inputs.items()}
            if not source:
                raise ValueError("no inputs given: pass batch_shape for a program over no features")
            shapes = {t.shape for t in source.values()}
            batch_shape = shapes.pop() if len(shapes) == 1 else torch.broadcast_shapes(*shapes)
            device = next(iter(source.values())).device
        else:
            device = next(iter(values.values())).device if values else torch.device("cpu")
        batch_shape = torch.Size(batch_shape)
        if backend == "auto":
            backend = "numba" if device.type == "cpu" and not self.torch_only else "torch"
        elif backend == "numba" and device.type != "cpu":
            raise ValueError(f"backend 'numba' needs CPU inputs, got device {device}")
        elif backend == "numba" and self.torch_only:
            raise ValueError(
                f"backend 'numba' cannot run primitives {self.torch_only} (no VM opcode); use backend 'auto' or 'torch'"
            )
        if backend == "torch":
            result = _run_torch(self.plan(device, dtype), values)
            result = make_finite(result if result.dtype == dtype else result.to(dtype)).to(torch.float32)
            return result.expand(batch_shape).contiguous() if result.shape != batch_shape else result
        assembly = self._assembled(dtype)
        n = batch_shape.numel()
        flat = {}
        for k, v in values.items():
            if v.shape != batch_shape:
                v = v.expand(batch_shape)
            if v.requires_grad:
                v = v.detach()
            a = v.numpy()
            flat[k] = a if a.ndim == 1 else a.reshape(n)
        out = assembly(flat, n, _NP_DTYPES[dtype])
        return torch.from_numpy(out if len(batch_shape) == 1 else out.reshape(tuple(batch_shape)))

    def _assembled(self, dtype: torch.dtype) -> Assembly:
        assembly = self._assembly.get(dtype)
        if assembly is None:
            plan = self.plan(torch.device("cpu"), dtype)
            assembly = self._assembly[dtype] = Assembly(plan, self.features, DIV_EPS, REWARD_BOUND)
        return assembly

    def on_numpy(self, inputs: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        """Evaluate in float32 on ``[n]`` numpy arrays: the lean path of a single env (the gymnasium wrapper).

        The register machine without torch's per-call costs (several microseconds a call, more than the
        program's arithmetic on one env); the same values as :meth:`__call__`'s CPU float32 result.

        Args:
            inputs: feature name to ``[n]`` array, every used feature: float32 (bool features: bool), or any
                numeric dtype, cast as loaded (to float32, and to ``!= 0`` for bool features).
            n: the batch size (the size of a program over no features).

        Returns:
            float32 ``[n]``, finite.
        """
        if self.torch_only or not self.used:
            kinds = {k: torch.bool if self.features[k] is bool else torch.float32 for k in self.used}
            tensors = {k: torch.as_tensor(inputs[k]).to(kinds[k]) for k in self.used if k in inputs}
            return self(tensors, batch_shape=None if tensors else (n,)).numpy()  # a missing one: __call__'s error
        try:
            return self._assembled(torch.float32)(inputs, n, "float32")
        except KeyError:
            missing = [k for k in self.used if k not in inputs]
            used, got = self.used, sorted(inputs)
            raise ValueError(f"missing features {missing}; the program uses {used}, got {got}") from None

    def _call_numba_fast(self, inputs: Mapping[str, torch.Tensor], dtype: torch.dtype) -> torch.Tensor | None:
        """The common CPU case with few Python steps, or None to take the general path.

        It applies when every used feature is a CPU tensor without grad, of the
        program's dtype (bool features: ``torch.bool``), all of one shape.
        """
        assembly = self._assembly.get(dtype)
        if assembly is None or not self.used:
            return None
        np_dtype = _NP_DTYPES[dtype]
        flat, shape = {}, None
        for name in self.used:
            t = inputs.get(name)
            if t is None or t.dtype is not (torch.bool if self.features[name] is bool else dtype):
                return None
            try:
                a = t.numpy()  # raises for grad-tracking or non-CPU tensors
            except (RuntimeError, TypeError):
                return None
            if shape is None:
                shape = a.shape
            elif a.shape != shape:
                return None
            flat[name] = a
        if len(shape) != 1:
            if len(shape) >= 2 and shape[-1] == 1:
                shape = shape[:-1]
            flat = {k: a.reshape(-1) for k, a in flat.items()}
        out = assembly(flat, flat[self.used[0]].shape[0], np_dtype)
        return torch.from_numpy(out if len(shape) == 1 else out.reshape(shape))


def _run_torch(plan: list[tuple], values: dict[str, torch.Tensor]) -> torch.Tensor:
    stack: list[torch.Tensor] = []
    temp: list[bool] = []  # whether stack[i] is an intermediate this call owns
    for kind, payload, arity in plan:
        if kind == _FEATURE:
            stack.append(values[payload])
            temp.append(False)
        elif kind == _CONST:
            stack.append(payload)
            temp.append(False)
        elif kind == _DIV_BY_CONST:
            a = stack.pop()
            stack.append(a.div_(payload) if temp.pop() else a / payload)
            temp.append(True)
        else:
            args = stack[-arity:]
            owned = temp[-arity:]
            del stack[-arity:], temp[-arity:]
            inplace = payload.inplace_fn
            if inplace is not None and owned[0] and (args[1].ndim == 0 or args[0].shape == args[1].shape):
                out = inplace(args[0], args[1])
            else:
                out = payload.torch_fn(*args)
            stack.append(out)
            temp.append(True)
    (result,) = stack
    return result
