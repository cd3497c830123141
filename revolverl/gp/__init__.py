"""The reward-program language (the paper's Table I) and its evolution."""

from revolverl.gp.compile import REWARD_BOUND, CompiledProgram
from revolverl.gp.operators import GPConfig, make_toolbox
from revolverl.gp.primitives import (
    DIV_EPS,
    PRIMITIVES,
    Primitive,
    make_pset,
    normalize_features,
    register_primitive,
    unregister_primitive,
)
from revolverl.gp.program import RewardProgram

__all__ = [
    "DIV_EPS",
    "PRIMITIVES",
    "REWARD_BOUND",
    "CompiledProgram",
    "GPConfig",
    "Primitive",
    "RewardProgram",
    "make_pset",
    "make_toolbox",
    "normalize_features",
    "register_primitive",
    "unregister_primitive",
]
