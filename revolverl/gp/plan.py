"""The kinds of a compiled program's plan steps, shared by :mod:`~revolverl.gp.compile` (which writes
plans) and :mod:`~revolverl.gp.vm` (which assembles them), so neither imports the other's internals."""

FEATURE, CONST, OP, DIV, DIV_BY_CONST = range(5)  # (kind, payload, arity) steps, in postfix order
