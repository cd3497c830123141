"""The kinds of a compiled program's plan steps, shared by :mod:`~revolverl.gp.compile` (which writes
plans) and :mod:`~revolverl.gp.vm` (which assembles them), so neither imports the other's internals."""

# (kind, payload, arity) steps, in postfix order; an OP's payload is its Primitive record
FEATURE, CONST, OP, DIV_BY_CONST = range(4)
