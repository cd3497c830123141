import math

import pytest

from revolverl.gp import DIV_EPS, make_pset
from revolverl.gp.primitives import protected_div, uniform_constant
from tests.conftest import MIXED

TABLE_I = {
    "add": ([float, float], float),
    "sub": ([float, float], float),
    "mul": ([float, float], float),
    "div": ([float, float], float),
    "and_": ([bool, bool], bool),
    "or_": ([bool, bool], bool),
    "not_": ([bool], bool),
    "eq": ([float, float], bool),
    "lt": ([float, float], bool),
    "gt": ([float, float], bool),
    "if_bool": ([bool, bool, bool], bool),
    "if_float": ([bool, float, float], float),
}


def test_pset_holds_exactly_table_one():
    pset = make_pset(MIXED)
    prims = {p.name: (p.args, p.ret) for ps in pset.primitives.values() for p in ps}
    assert prims == TABLE_I
    assert pset.ret is float
    assert pset.arguments == list(MIXED)


def test_pset_terminals_are_features_bools_and_constant():
    pset = make_pset(MIXED, const_range=(-3.0, 2.0))
    floats = pset.terminals[float]
    bools = pset.terminals[bool]
    assert {t.value for t in floats if hasattr(t, "value") and isinstance(t.value, str)} == {
        "x_velocity",
        "ctrl_0",
        "ctrl_1",
    }
    assert {t.value for t in bools if hasattr(t, "value")} == {"is_healthy", "done_flag", True, False}
    ephemerals = [t for t in floats if isinstance(t, type)]
    assert len(ephemerals) == 1
    values = [ephemerals[0]().value for _ in range(500)]
    assert all(-3.0 <= v <= 2.0 for v in values)
    assert min(values) < -2.0 and max(values) > 1.0


def test_pset_is_cached_and_accepts_type_names():
    assert make_pset({"a": "float", "b": "bool"}) is make_pset({"a": float, "b": bool})


@pytest.mark.parametrize(
    "features, message",
    [
        ({"add": float}, "clashes"),
        ({"True": bool}, "clashes"),
        ({"const": float}, "clashes"),  # the ephemeral constant's name
        ({"1x": float}, "not a valid identifier"),
        ({"x": int}, "accepted types: float, bool"),
        ({"x": "double"}, "accepted types: float, bool"),
    ],
)
def test_bad_schema_is_one_clear_error(features, message):
    with pytest.raises(ValueError, match=message):
        make_pset(features)


def test_bad_const_range():
    with pytest.raises(ValueError, match="low <= high"):
        make_pset(MIXED, const_range=(1.0, -1.0))


def test_protected_div():
    assert protected_div(3.0, 0.0) == 1.0
    assert protected_div(3.0, DIV_EPS / 2) == 1.0
    assert protected_div(3.0, -DIV_EPS / 2) == 1.0
    assert protected_div(3.0, 2.0) == 1.5
    assert math.isclose(protected_div(1.0, 2 * DIV_EPS), 1 / (2 * DIV_EPS))


def test_uniform_constant_in_range():
    assert all(-0.5 <= uniform_constant(-0.5, 0.5) <= 0.5 for _ in range(100))
