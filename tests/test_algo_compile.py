"""``algo.compile``: its three states, ``auto``'s choice per training, and where Inductor caches.

No test here compiles anything: ``torch.compile`` is lazy, and :class:`PPOCore` only wraps its step.
"""

import os

import pytest
from _recipes import compose_config

from revolverl import tasks
from revolverl.api.config import EvolveConfig, TrainConfig, load
from revolverl.envs import make_env
from revolverl.rl import PPOConfig
from revolverl.rl.core import AUTO_COMPILE_FRAMES, PPOCore, compiles, inductor_cache_dir
from revolverl.rl.networks import BatchedActorCritic, make_actor_critic


def _core(name: str, cfg: PPOConfig) -> PPOCore:
    task = tasks.get(name)
    spec = make_env(task, num_envs=2).action_spec
    ac = make_actor_critic(task.obs_dim, spec, task.discrete_actions, obs_categories=task.obs_categories)
    return PPOCore(BatchedActorCritic([ac]), cfg)


@pytest.mark.parametrize(
    "value, mode", [("auto", "auto"), ("AUTO", "auto"), (True, True), ("true", True), (False, False), ("False", False)]
)
def test_compile_takes_auto_true_and_false(value, mode):
    assert PPOConfig(compile=value).compile == mode


def test_a_bad_compile_value_is_one_error_naming_it_and_the_accepted_ones():
    with pytest.raises(ValueError, match=r"^algo.compile='always' is invalid: must be auto, true or false$"):
        PPOConfig(compile="always")
    with pytest.raises(ValueError, match=r"algo.compile='maybe' is invalid: must be auto, true or false"):
        load(TrainConfig, {"env": {"name": "mock"}, "algo": {"compile": "maybe"}})
    # the command line's true/false arrive as booleans, auto as a string
    assert load(TrainConfig, {"env": {"name": "mock"}, "algo": {"compile": False}}).algo.compile is False
    assert compose_config("train", ["env=hopper", "algo.compile=true"]).algo.compile is True


def test_auto_keeps_the_main_job_eager():
    # the main job: scripts/run.sh's default arguments (Taxi, experiment=quick, 200k frames)
    job = ["env=taxi", "experiment=quick", "gp.pop=24", "gp.generations=6", "evaluator.batch=12",
           "gp.fidelity.kind=halving"]  # fmt: skip
    cfg = load(EvolveConfig, compose_config("evolve", job))
    assert (cfg.env.name, cfg.algo.frames, cfg.algo.compile) == ("taxi", 200_000, "auto")
    assert not compiles(cfg.algo, discrete=bool(tasks.get("taxi").discrete_actions))
    assert _core("taxi", cfg.algo)._grads is None  # PPOCore resolves through compiles()


def test_auto_compiles_a_long_hopper_training_and_not_a_short_one():
    long = load(TrainConfig, compose_config("train", ["env=hopper", "algo.frames=1000000"])).algo
    assert long.compile == "auto" and compiles(long, discrete=False)
    core = _core("hopper", long)
    assert core._grads is not None and core._sample is not core.net.sample  # both graphs wrapped
    short = PPOConfig(frames=AUTO_COMPILE_FRAMES - 2048, frames_per_batch=2048)
    assert not compiles(short, discrete=False) and _core("hopper", short)._grads is None
    assert compiles(PPOConfig(frames=AUTO_COMPILE_FRAMES), discrete=False)
    # the states the user sets win over auto's rule, either way
    assert not compiles(PPOConfig(frames=1_000_000, compile=False), discrete=False)
    assert compiles(PPOConfig(frames=2048, compile=True), discrete=True)


def test_auto_is_eager_on_a_gpu(monkeypatch):
    import revolverl.rl.ppo as ppo

    monkeypatch.setattr(ppo, "check_device", lambda device: None)  # no GPU needed to build the config
    assert not compiles(PPOConfig(frames=1_000_000, device="cuda"), discrete=False)


def test_inductor_cache_is_a_per_user_folder_unless_the_user_set_one(monkeypatch, tmp_path):
    from torch._inductor.runtime.cache_dir_utils import cache_dir

    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", "unset below")  # restored (removed) at teardown
    monkeypatch.delenv("TORCHINDUCTOR_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert inductor_cache_dir() == str(tmp_path / "xdg" / "revolverl" / "inductor")
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert inductor_cache_dir() == os.path.join(os.path.expanduser("~"), ".cache", "revolverl", "inductor")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    _core("hopper", PPOConfig(frames=2048, frames_per_batch=2048, compile=True))
    assert os.environ["TORCHINDUCTOR_CACHE_DIR"] == str(tmp_path / "xdg" / "revolverl" / "inductor")
    assert cache_dir() == os.environ["TORCHINDUCTOR_CACHE_DIR"]  # where Inductor itself will look
    # an eager core leaves the environment alone
    monkeypatch.delenv("TORCHINDUCTOR_CACHE_DIR")
    _core("hopper", PPOConfig(frames=2048, frames_per_batch=2048, compile=False))
    assert "TORCHINDUCTOR_CACHE_DIR" not in os.environ


def test_a_user_set_inductor_cache_dir_is_kept(monkeypatch, tmp_path):
    mine = str(tmp_path / "my_cache")
    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", mine)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert inductor_cache_dir() == mine
    _core("hopper", PPOConfig(frames=2048, frames_per_batch=2048, compile=True))
    assert os.environ["TORCHINDUCTOR_CACHE_DIR"] == mine
    assert not (tmp_path / "xdg").exists()
