"""A register machine, compiled with Numba, that runs a reward program on CPU.

Each instruction is one tight loop over the whole batch (LLVM vectorises the
arithmetic and turns if-then-else and the protected division into blends), so
a tree costs one pass over memory per node and no Python per node. The
results equal the torch path bit for bit: the same IEEE operations in the same
dtype, nothing fused.
"""

from __future__ import annotations

import threading

import numba
import numpy as np

from revolverl.gp.plan import CONST as _CONST
from revolverl.gp.plan import DIV_BY_CONST as _DIV_BY_CONST
from revolverl.gp.plan import FEATURE as _FEATURE

# opcodes: float bank F, bool bank B; a primitive's record names its own (``Primitive.opcode``)
N_OPCODES = 12
F_ADD, F_SUB, F_MUL, F_DIV, F_SEL, B_AND, B_OR, B_NOT, B_EQ, B_LT, B_GT, B_SEL = range(N_OPCODES)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def run(code, fr, br, scalars, root, out):  # pragma: no cover - compiled
    """Execute ``code`` (rows: op, dst, a, b, c) over the register banks; write finite ``fr[root]`` to ``out``.

    ``scalars`` holds (1.0, div_eps, bound) in the float bank's dtype. Rows are taken
    as 1-d views so that each loop is a plain, vectorisable array loop;
    ``error_model="numpy"`` gives IEEE division (no Python zero-division check).
    """
    n = fr.shape[1]
    one, eps, bound = scalars[0], scalars[1], scalars[2]
    for k in range(code.shape[0]):
        op, d, a, b, c = code[k, 0], code[k, 1], code[k, 2], code[k, 3], code[k, 4]
        if op <= F_SEL:
            z, x, y, m = fr[d], fr[a], fr[b], br[c]
            if op == F_ADD:
                for i in range(n):
                    z[i] = x[i] + y[i]
            elif op == F_SUB:
                for i in range(n):
                    z[i] = x[i] - y[i]
            elif op == F_MUL:
                for i in range(n):
                    z[i] = x[i] * y[i]
            elif op == F_DIV:
                for i in range(n):  # both sides computed, then a select: branch-free, vectorised
                    q = y[i]
                    r = x[i] / q
                    z[i] = one if abs(q) < eps else r
            else:
                for i in range(n):
                    xi, yi = x[i], y[i]
                    z[i] = xi if m[i] else yi
        elif op <= B_NOT or op == B_SEL:
            w, u, v, m = br[d], br[a], br[b], br[c]
            if op == B_AND:
                for i in range(n):
                    w[i] = u[i] & v[i]
            elif op == B_OR:
                for i in range(n):
                    w[i] = u[i] | v[i]
            elif op == B_NOT:
                for i in range(n):
                    w[i] = u[i] ^ True
            else:
                for i in range(n):
                    mi = m[i]
                    w[i] = (mi & u[i]) | ((mi ^ True) & v[i])
        else:
            w, x, y = br[d], fr[a], fr[b]
            if op == B_EQ:
                for i in range(n):
                    w[i] = x[i] == y[i]
            elif op == B_LT:
                for i in range(n):
                    w[i] = x[i] < y[i]
            else:
                for i in range(n):
                    w[i] = x[i] > y[i]
    r = fr[root]
    for i in range(n):
        v = r[i]
        if v != v:
            v = 0.0
        elif v > bound:
            v = bound
        elif v < -bound:
            v = -bound
        out[i] = v


class Assembly:
    """A postfix plan (see :mod:`revolverl.gp.compile`) assembled into register-machine code.

    Features and constants get registers of their own, filled before the run;
    the result of an operation goes to a free temporary register other than its operands'.
    Every primitive of the plan must have an opcode.

    Args:
        plan: the postfix plan; an operation's payload is its :class:`~revolverl.gp.primitives.Primitive`.
        features: the program's feature schema.
        div_eps: the protected division's threshold (given by the caller, as ``bound`` is:
            :mod:`~revolverl.gp.primitives` imports this module for its opcodes).
        bound: results are clamped to ``[-bound, bound]``.

    Attributes:
        code: int64 ``[n_instr, 5]`` instructions (op, dst, a, b, c).
        n_float, n_bool: register counts of each bank.
        loads: ``(bank, register, feature name)`` to fill before running.
        consts: ``(bank, register, value)`` to fill before running.
        root: float register holding the result.
    """

    def __init__(self, plan: list[tuple], features: dict[str, type], div_eps: float, bound: float):
        free: dict[str, list[int]] = {"f": [], "b": []}
        count = {"f": 0, "b": 0}
        fixed: dict[tuple[str, object], int] = {}

        def fresh(bank: str) -> int:
            count[bank] += 1
            return count[bank] - 1

        def fixed_reg(bank: str, what: object, is_feature: bool) -> int:
            key = (bank, ("feature", what) if is_feature else ("const", repr(what)))
            if key not in fixed:
                fixed[key] = reg = fresh(bank)
                (self.loads if is_feature else self.consts).append((bank, reg, what))
            return fixed[key]

        self.loads: list[tuple[str, int, object]] = []
        self.consts: list[tuple[str, int, object]] = []
        code: list[tuple[int, int, int, int, int]] = []
        stack: list[tuple[str, int, bool]] = []  # (bank, register, is temporary)
        for kind, payload, arity in plan:
            if kind == _FEATURE:
                bank = "b" if features[payload] is bool else "f"
                stack.append((bank, fixed_reg(bank, payload, True), False))
                continue
            if kind == _CONST:
                value = payload.item()
                bank = "b" if isinstance(value, bool) else "f"
                stack.append((bank, fixed_reg(bank, value, False), False))
                continue
            if kind == _DIV_BY_CONST:
                stack.append(("f", fixed_reg("f", payload.item(), False), False))
                op, out_bank, arity = F_DIV, "f", 2
            else:
                op, out_bank = payload.opcode, "f" if payload.output is float else "b"
            args = stack[-arity:]
            del stack[-arity:]
            # the destination is taken before the operands' temporaries are freed: a loop whose
            # output aliases an input defeats LLVM's vectoriser (its overlap check fails), 2-4x slower
            dst = free[out_bank].pop() if free[out_bank] else fresh(out_bank)
            for bank, reg, is_temp in args:
                if is_temp:
                    free[bank].append(reg)
            regs = [r for _, r, _ in args]
            if arity == 3:  # if_*(cond, then, else): a=then, b=else, c=cond
                code.append((op, dst, regs[1], regs[2], regs[0]))
            else:
                code.append((op, dst, regs[0], regs[1] if arity > 1 else 0, 0))
            stack.append((out_bank, dst, True))
        ((_, self.root, _),) = stack
        self.code = np.array(code, dtype=np.int64).reshape(-1, 5)
        self.n_float, self.n_bool = count["f"], count["b"]
        self._scalars = (1.0, div_eps, bound)
        self._banks: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._lock = threading.Lock()

    def __call__(self, values: dict[str, np.ndarray], n: int, dtype: str) -> np.ndarray:
        """Run on ``[n]`` arrays (float features in ``dtype``, bool features as ``np.bool_``).

        Register banks (with the constants filled in) are kept for the last batch
        size and reused, so a call copies only the features in.

        Returns:
            float32 ``[n]``, made finite as in :func:`revolverl.gp.compile.make_finite`.
        """
        banks = self._banks.get(dtype)
        if banks is None or banks[0].shape[1] != n:
            fr = np.empty((max(self.n_float, 1), n), dtype=dtype)
            br = np.empty((max(self.n_bool, 1), n), dtype=np.bool_)
            for bank, reg, value in self.consts:
                (fr if bank == "f" else br)[reg] = value
            scalars = np.array(self._scalars, dtype=dtype)
            banks = self._banks[dtype] = (fr, br, scalars)
        fr, br, scalars = banks
        out = np.empty(n, dtype=np.float32)
        with self._lock:  # the banks are shared state
            for bank, reg, name in self.loads:
                (fr if bank == "f" else br)[reg] = values[name]
            run(self.code, fr, br, scalars, self.root, out)
        return out
