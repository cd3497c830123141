"""The compiled batch program equals a plain scalar evaluation, sample by sample."""

import random

import numpy as np
import pytest
import torch

from revolverl.gp import DIV_EPS, REWARD_BOUND, RewardProgram, make_pset, make_toolbox
from tests.conftest import MIXED


def scalar_eval(expr, sample, ftype):
    """Independent reference: recursive evaluation of the nested form on numpy scalars."""
    if isinstance(expr, bool):
        return expr
    if isinstance(expr, float):
        return ftype(expr)
    if isinstance(expr, str):
        return sample[expr]
    name, args = expr
    if name == "if_float" or name == "if_bool":
        c, a, b = (scalar_eval(x, sample, ftype) for x in args)
        return a if c else b
    v = [scalar_eval(x, sample, ftype) for x in args]
    match name:
        case "add":
            return ftype(v[0] + v[1])
        case "sub":
            return ftype(v[0] - v[1])
        case "mul":
            return ftype(v[0] * v[1])
        case "div":
            return ftype(1.0) if abs(v[1]) < ftype(DIV_EPS) else ftype(v[0] / v[1])
        case "and_":
            return bool(v[0] and v[1])
        case "or_":
            return bool(v[0] or v[1])
        case "not_":
            return not v[0]
        case "eq":
            return bool(v[0] == v[1])
        case "lt":
            return bool(v[0] < v[1])
        case "gt":
            return bool(v[0] > v[1])
    raise AssertionError(name)


def finite(x, ftype):
    x = ftype(x)
    if np.isnan(x):
        return 0.0
    return float(np.clip(x, -REWARD_BOUND, REWARD_BOUND))


def make_inputs(n, seed):
    """Random features with zeros, near-zero denominators and exact ties."""
    rng = np.random.default_rng(seed)
    pool = np.array([0.0, 1e-7, -1e-7, 5e-7, 1e-5, 1.0, -1.0, 0.5, 2.0, -3.0, 1e30, -1e30])
    out = {}
    tie = rng.normal(size=n)
    for name, typ in MIXED.items():
        if typ is bool:
            out[name] = rng.random(n) < 0.5
            continue
        x = rng.normal(scale=2.0, size=n)
        special = rng.random(n) < 0.3
        x[special] = rng.choice(pool, size=special.sum())
        ties = rng.random(n) < 0.15  # the same value in every float feature: exact ties for eq
        x[ties] = tie[ties]
        out[name] = x
    return out


@pytest.mark.parametrize("backend", ["numba", "torch"])
@pytest.mark.parametrize("dtype, ftype", [(torch.float64, np.float64), (torch.float32, np.float32)])
def test_compiled_equals_scalar_evaluation(dtype, ftype, backend):
    tb = make_toolbox(make_pset(MIXED))
    random.seed(42)
    n = 48
    raw = make_inputs(n, seed=0)
    inputs = {k: torch.as_tensor(v) for k, v in raw.items()}
    samples = [{k: (bool(v[i]) if MIXED[k] is bool else ftype(v[i])) for k, v in raw.items()} for i in range(n)]
    with np.errstate(all="ignore"):
        for _ in range(1000):
            p = RewardProgram(tb.individual(), MIXED)
            got = p(inputs, dtype=dtype, backend=backend)
            assert got.dtype == torch.float32 and got.shape == (n,)
            assert torch.isfinite(got).all()
            nested = p.nested()
            want = torch.tensor([finite(scalar_eval(nested, s, ftype), ftype) for s in samples], dtype=torch.float32)
            assert torch.equal(got, want), f"{p}: {got} != {want}"


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_shapes_trailing_one_and_broadcasting(backend):
    p = RewardProgram.from_string("if_float(lt(a, b), add(a, mul(b, 2.0)), div(b, a))", {"a": float, "b": float})
    a, b = torch.randn(4, 3), torch.randn(4, 3)
    r1 = p({"a": a, "b": b}, backend=backend)
    r2 = p({"a": a.unsqueeze(-1), "b": b.unsqueeze(-1)}, backend=backend)
    assert r1.shape == (4, 3) and r1.dtype == torch.float32
    assert torch.equal(r1, r2)
    torch.testing.assert_close(r1, torch.where(a < b, a + 2 * b, b / a))
    r3 = p({"a": a[:1], "b": b}, backend=backend)  # [1, 3] broadcasts against [4, 3]
    torch.testing.assert_close(r3, p({"a": a[:1].expand(4, 3), "b": b}, backend=backend))


def test_backends_agree_and_bad_backend():
    p = RewardProgram.from_string("if_float(gt(a, 0.0), div(1.0, a), sub(a, a))", {"a": float})
    x = torch.tensor([0.0, 1e-7, 2.0, -3.0, float("nan")])
    assert torch.equal(p({"a": x}, backend="numba"), p({"a": x}, backend="torch"))
    with pytest.raises(ValueError, match="unknown backend 'jax'"):
        p({"a": x}, backend="jax")
    with pytest.raises(ValueError, match=r"dtype torch\.float16"):
        p({"a": x}, dtype=torch.float16)


def test_constant_program_broadcasts_to_batch():
    p = RewardProgram.from_string("-1.0", {"a": float})
    assert torch.equal(p({"a": torch.zeros(5, 2)}), -torch.ones(5, 2))
    assert p({}, batch_shape=(3,)).shape == (3,)
    with pytest.raises(ValueError, match="batch_shape"):
        p({})


def test_bool_features_from_floats_and_missing_feature():
    f = {"a": float, "flag": bool}
    p = RewardProgram.from_string("if_float(flag, a, -1.0)", f)
    out = p({"a": torch.tensor([2.0, 3.0]), "flag": torch.tensor([1.0, 0.0])})
    assert out.tolist() == [2.0, -1.0]
    with pytest.raises(ValueError, match=r"missing features \['flag'\]"):
        p({"a": torch.tensor([2.0])})


@pytest.mark.parametrize("backend", ["numba", "torch"])
def test_non_finite_made_finite(backend):
    p = RewardProgram.from_string("mul(a, a)", {"a": float})
    out = p({"a": torch.tensor([1e30, float("nan"), float("inf"), 2.0])}, backend=backend)
    assert out.tolist() == [REWARD_BOUND, 0.0, REWARD_BOUND, 4.0]
    q = RewardProgram.from_string("a", {"a": float})
    assert q({"a": torch.tensor([-float("inf"), float("nan")])}, backend=backend).tolist() == [-REWARD_BOUND, 0.0]


def test_result_is_on_the_input_device_and_writable():
    p = RewardProgram.from_string("1.5", {"a": float})
    out = p({"a": torch.zeros(3)})
    out[0] = 2.0
    assert out.tolist() == [2.0, 1.5, 1.5]
    if torch.cuda.is_available():
        assert p({"a": torch.zeros(3, device="cuda")}).device.type == "cuda"


def test_repeated_cpu_calls_take_the_fast_path_with_the_same_results():
    # after the first call the assembly exists and calls skip the general checks; every
    # input layout the general path accepts must give the same values on the fast path
    p = RewardProgram.from_string(
        "if_float(flag, div(a, b), sub(a, mul(b, 3.0)))", {"a": float, "b": float, "flag": bool}
    )
    a, b, flag = torch.randn(6, 5), torch.randn(6, 5), torch.rand(6, 5) < 0.5
    cases = [
        {"a": a, "b": b, "flag": flag},
        {"a": a.unsqueeze(-1), "b": b.unsqueeze(-1), "flag": flag.unsqueeze(-1)},
        {"a": a.T, "b": b.T, "flag": flag.T},  # non-contiguous
        {"a": a[:, ::2], "b": b[:, ::2], "flag": flag[:, ::2]},
        {"a": a.clone().requires_grad_(), "b": b, "flag": flag},
        {"a": a, "b": b.double(), "flag": flag.float()},  # other dtypes: the general path converts
    ]
    for inputs in cases:
        want = p(inputs, backend="torch")
        first, again = p(inputs), p(inputs)
        assert torch.equal(first, want) and torch.equal(again, want)
        assert again.shape == want.shape == inputs["flag"].shape[: want.dim()]


def test_on_numpy_equals_the_tensor_call():
    """One env's lean path (numpy in, numpy out) gives the CPU float32 call's values, bit for bit."""
    tb = make_toolbox(make_pset(MIXED))
    random.seed(7)
    raw = make_inputs(32, seed=1)
    arrays = {k: (v if MIXED[k] is bool else v.astype(np.float32)) for k, v in raw.items()}
    tensors = {k: torch.as_tensor(v) for k, v in arrays.items()}
    uncast = {k: arrays[k].astype(np.float64) for k in arrays}
    with np.errstate(all="ignore"):
        for _ in range(300):
            p = RewardProgram(tb.individual(), MIXED)
            got = p.on_numpy(arrays, 32)
            assert got.dtype == np.float32 and got.shape == (32,)
            assert np.array_equal(got, p(tensors).numpy()), str(p)
            # uncast inputs (the wrapper's: float64 columns, bool features as 0/1 floats) are cast as loaded
            assert np.array_equal(p.on_numpy(uncast, 32), got), str(p)
    assert RewardProgram.from_string("-1.5", MIXED).on_numpy({}, 3).tolist() == [-1.5] * 3
    p = RewardProgram.from_string("if_float(is_healthy, ctrl_0, 2.0)", MIXED)
    with pytest.raises(ValueError, match=r"missing features \['is_healthy'\]; the program uses \['ctrl_0', 'is_h"):
        p.on_numpy({"ctrl_0": arrays["ctrl_0"]}, 32)
