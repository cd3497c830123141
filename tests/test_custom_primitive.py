"""A primitive added from one record: parsed, printed, simplified, compiled (on torch), exported and evolved."""

import math
import operator

import pytest
import sympy as sp
import torch

import revolverl.gp.compile as compile_module
from revolverl import tasks
from revolverl.evaluation import EvalSpec, Evaluator, evaluate_expression
from revolverl.gp import (
    PRIMITIVES,
    CompiledProgram,
    Primitive,
    RewardProgram,
    make_pset,
    register_primitive,
    unregister_primitive,
)
from revolverl.gp.evolution import Evolution, EvolutionConfig
from revolverl.gp.primitives import TABLE_I
from revolverl.gp.vm import F_ADD

F = {"x": float, "y": float, "flag": bool}
MAX = Primitive("max", (float, float), float, max, torch.maximum, commutative=True)
GE = Primitive("ge", (float, float), bool, operator.ge, torch.ge)  # a bool result, no infix or sympy form


@pytest.fixture
def custom():
    """``max`` and ``ge`` registered for the test, and removed after it."""
    before = make_pset(F)
    register_primitive(MAX)
    register_primitive(GE)
    try:
        yield before
    finally:
        unregister_primitive("max")
        unregister_primitive("ge")
    assert "max" not in PRIMITIVES and make_pset(F) is not before  # the cache was dropped again
    assert "max" not in {p.name for ps in make_pset(F).primitives.values() for p in ps}


def test_parse_print_simplify_compile_and_export(custom, monkeypatch):
    pset = make_pset(F)
    assert pset is not custom and {"max", "ge"} <= {p.name for ps in pset.primitives.values() for p in ps}
    p = RewardProgram.from_string("add(max(y, x), if_float(ge(x, 1.0), max(max(x, 2.0), -1.0), 0.5))", F)
    assert RewardProgram.from_string(str(p), F) == p
    assert p.to_infix() == "max(y, x) + (max(max(x, 2.0), -1.0) if ge(x, 1.0) else 0.5)"
    # commutative: arguments sorted, the chain flattened, its constants folded with the scalar max
    assert p.canonical == "add(if_float(ge(x, 1.0), max(2.0, x), 0.5), max(x, y))"
    assert RewardProgram.from_string("max(y, x)", F).key == RewardProgram.from_string("max(x, y)", F).key
    assert RewardProgram.from_string("max(1.0, -3.0)", F).canonical == "1.0"

    def no_vm(*args, **kwargs):
        raise AssertionError("the register machine was chosen for a primitive without an opcode")

    monkeypatch.setattr(compile_module, "Assembly", no_vm)
    x, y = torch.tensor([-1.0, 0.5, 1.0, 3.0]), torch.tensor([0.0, 2.0, -4.0, 1.0])
    want = torch.maximum(y, x) + torch.where(x >= 1.0, torch.maximum(x, torch.tensor(2.0)), 0.5)
    assert want.tolist() == [0.5, 2.5, 3.0, 6.0]
    inputs = {"x": x, "y": y, "flag": x > 0}
    for _ in range(2):  # the second call would take the fast path, were there an assembly
        assert torch.equal(p(inputs), want)
    assert torch.equal(p.simplified()(inputs), want)
    assert torch.equal(p(inputs, dtype=torch.float64, backend="torch"), want)
    assert CompiledProgram(list(p.tree), F).torch_only == ["ge", "max"]
    # one env's numpy path (the gymnasium wrapper's) falls back to torch ops alike
    arrays = {k: v.numpy() for k, v in inputs.items()}
    assert p.on_numpy(arrays, 4).tolist() == want.tolist()
    uncast = {k: v.astype("float64") for k, v in arrays.items()}  # cast as the register machine would
    assert p.on_numpy(uncast, 4).tolist() == want.tolist()
    with pytest.raises(ValueError, match=r"backend 'numba' cannot run primitives \['ge', 'max'\] \(no VM opcode\)"):
        p(inputs, backend="numba")

    # no sympy form: undefined functions of their names, a sympy Boolean for the bool result
    xs, ys, fmax = sp.Symbol("x", real=True), sp.Symbol("y", real=True), sp.Function("max")
    expr = p.to_sympy()
    assert expr.has(fmax(ys, xs)) and expr.has(fmax(fmax(xs, 2), -1))
    (piecewise,) = expr.atoms(sp.Piecewise)
    cond = piecewise.args[0].cond
    assert isinstance(cond, sp.logic.boolalg.Boolean) and cond.func.__name__ == "ge" and cond.args == (xs, 1)
    assert r"\operatorname{ge}\left(\mathrm{x}, 1\right)" in p.to_latex()


def test_a_primitive_with_an_opcode_runs_on_the_register_machine():
    plus = Primitive("plus", (float, float), float, operator.add, torch.add, commutative=True, opcode=F_ADD)
    register_primitive(plus)
    try:
        p = RewardProgram.from_string("plus(x, mul(y, 3.0))", F)
        inputs = {"x": torch.tensor([1.0, -2.0]), "y": torch.tensor([0.5, 4.0]), "flag": torch.tensor([True, False])}
        assert p(inputs, backend="numba").tolist() == [2.5, 10.0]
        assert CompiledProgram(list(p.tree), F).torch_only == []
    finally:
        unregister_primitive("plus")


X, Y = torch.linspace(-2, 2, 64), torch.cos(torch.linspace(0, 6, 64))
TARGET = torch.maximum(X, Y)


def _regression(programs):
    return [-float(((p({"x": X, "y": Y, "flag": X > 0}) - TARGET) ** 2).mean()) for p in programs]


def test_gp_evolves_with_it_and_finds_max(custom):
    evo = Evolution(F, EvolutionConfig(pop=30, generations=6), _regression, seed=0)
    evo.initialise()
    uses = sum("max(" in str(ind) for ind in evo.population)
    while not evo.done:
        evo.step()
    best, fitness = evo.best()
    assert uses > 0 and "max" in str(best)
    assert fitness == 0.0 and torch.equal(best({"x": X, "y": Y, "flag": X > 0}), TARGET)


MOCK_ALGO = {"frames": 1024, "frames_per_batch": 512, "num_envs": 4, "minibatch_size": 256, "epochs": 1,
             "eval_episodes": 2}  # fmt: skip


def test_a_real_evolve_on_the_mock_task_trains_programs_that_use_it(custom):
    features = tasks.get("mock").features
    spec = EvalSpec(task="mock", task_options={}, algo=MOCK_ALGO, seeds=[0])
    evaluator = Evaluator(spec, "serial")  # in this process, where the primitive is registered
    trained = {}

    def score(programs):
        results = evaluator.evaluate(programs)
        trained.update({str(p): r for p, r in zip(programs, results, strict=True)})
        return results

    seed = "max(x_velocity, mul(-1.0, ctrl_cost))"
    evo = Evolution(features, EvolutionConfig(pop=4, generations=1), score, seed=0)
    evo.initialise(seeds=[RewardProgram.from_string(seed, features)])
    evo.step()
    assert evo.done and [s.gen for s in evo.logbook] == [0, 1]
    result = trained[seed]
    assert result.error is None and result.frames == MOCK_ALGO["frames"] and math.isfinite(result.fitness)
    assert evaluate_expression(spec, seed).fitness == result.fitness  # a training of its own: the same value
    assert evo.best()[1] == max(r.fitness for r in trained.values())


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: Primitive("add", (float, float), float, max, torch.maximum), "name 'add' is taken"),
        (lambda: Primitive("const", (float,), float, abs, torch.abs), "name 'const' is taken"),
        (lambda: Primitive("1x", (float,), float, abs, torch.abs), "must be an identifier"),
        (lambda: Primitive("ab", (int,), float, abs, torch.abs), r"inputs \(<class 'int'>,\) must be one or more"),
        (lambda: Primitive("ab", (float,), str, abs, torch.abs), "output <class 'str'> must be float or bool"),
        (lambda: Primitive("ab", (float, float), float, lambda a: a, torch.add), "does not take 2 arguments"),
        (lambda: Primitive("ab", (float,), float, abs, "abs"), "torch_fn='abs' must be callable"),
        (lambda: Primitive("ab", (bool, float), float, max, torch.maximum, commutative=True), "one type"),
        (lambda: Primitive("ab", (float, float), float, max, torch.maximum, identity=0), "identity=0 needs"),
        (lambda: Primitive("ab", (float,), float, abs, torch.abs, infix="|{1}|"), "format string over 1 arg"),
        (lambda: Primitive("ab", (float,), float, abs, torch.abs, opcode=99), "opcode=99 must be None or"),
        (lambda: "abs", "register_primitive takes a Primitive"),
    ],
)
def test_bad_primitives_are_one_clear_error(make, message):
    with pytest.raises(ValueError, match=message):
        register_primitive(make())
    assert PRIMITIVES.keys() == TABLE_I  # nothing was added


def test_builtins_stay_and_names_clash_with_features(custom):
    with pytest.raises(ValueError, match="one of the paper's Table I"):
        unregister_primitive("add")
    with pytest.raises(ValueError, match=r"no primitive 'nope'; registered ones: \['ge', 'max'\]"):
        unregister_primitive("nope")
    with pytest.raises(ValueError, match="feature name 'max' clashes"):
        make_pset({"max": float})
