"""Security: expressions and reward files are data. The parser, fuzzed, only ever raises its own ValueError."""

import builtins
import json

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from revolverl.gp import DIV_EPS, REWARD_BOUND, RewardProgram
from revolverl.gp.compile import CompiledProgram
from revolverl.gp.program import FORMAT, FORMAT_VERSION
from revolverl.gp.vm import Assembly

F = {"x": float, "y": float, "flag": bool}
TOKENS = ["add", "sub", "mul", "div", "and_", "or_", "not_", "eq", "lt", "gt", "if_bool", "if_float", "x", "y", "flag"]
TOKENS += ["True", "False", "1.5", "-2", "1e3", "nan", "inf", "(", ")", ",", " ", "__import__", "os", "'"]


def _parse_or_clear_error(text: str) -> None:
    try:
        p = RewardProgram.from_string(text, F)
    except ValueError as err:
        assert str(err)  # a message, never empty
        return
    assert RewardProgram.from_string(str(p), F) == p  # what parses round-trips


@settings(max_examples=400, deadline=None)
@given(st.text(max_size=80))
def test_random_strings(text):
    _parse_or_clear_error(text)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.sampled_from(TOKENS), max_size=40))
def test_random_token_sequences(tokens):
    _parse_or_clear_error("".join(tokens))


json_values = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4),
    max_leaves=12,
)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(["format", "version", "features", "expression", "metadata", "x"]), json_values))
def test_random_reward_documents(data):
    try:
        RewardProgram.from_dict(data)
    except ValueError as err:
        assert str(err)


def test_no_eval_or_exec_while_parsing_or_compiling(monkeypatch, tmp_path):
    def forbidden(*args, **kwargs):
        raise AssertionError("eval/exec called")

    for name in ("eval", "exec"):
        monkeypatch.setattr(builtins, name, forbidden)
    for hostile in ("__import__('os').system('touch pwned')", "add(x, __import__)", "x; import os", "lambda: 1"):
        with pytest.raises(ValueError):
            RewardProgram.from_string(hostile, F)
    path = tmp_path / "reward.json"
    path.write_text(json.dumps({"format": FORMAT, "version": FORMAT_VERSION, "features": {"x": "float"},
                                "expression": "__import__('os')"}))  # fmt: skip
    with pytest.raises(ValueError, match="cannot parse"):
        RewardProgram.load(path)
    p = RewardProgram.from_string("if_float(flag, div(x, y), mul(x, -1.5))", F)
    compiled = CompiledProgram(list(p.tree), F)  # the tree -> postfix plan -> register-machine code
    Assembly(compiled.plan(torch.device("cpu"), torch.float32), F, DIV_EPS, REWARD_BOUND)
    monkeypatch.undo()  # running the kernel imports numpy.ma lazily, and imports use exec
    out = p({"x": torch.ones(3), "y": torch.zeros(3), "flag": torch.tensor([True, False, True])})
    assert out.tolist() == [1.0, -1.5, 1.0]
    assert not (tmp_path / "pwned").exists()
