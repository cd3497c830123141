"""LISR: settings checks, tree inputs, the tree's reward in the batch, fitness, selection and the champion."""

import itertools
import json
import math
import random

import numpy as np
import pytest
import torch

from revolverl import baselines, tasks
from revolverl.baselines import lisr
from revolverl.gp.operators import GPConfig, make_toolbox
from revolverl.gp.primitives import make_pset
from revolverl.gp.program import RewardProgram
from revolverl.rl.episodes import evaluate
from revolverl.rl.ppo import PPOConfig, PPOLearner

TINY = PPOConfig(frames=1024, frames_per_batch=256, num_envs=4, minibatch_size=128, epochs=2, lr=1e-3, eval_episodes=0)


@pytest.mark.parametrize(
    "options, key",
    [
        ({"pop": 1}, "pop"),
        ({"pop": 2.5}, "pop"),
        ({"elites": 0}, "elites"),
        ({"pop": 3, "elites": 3}, "elites"),
        ({"tournament": 0}, "tournament"),
        ({"segment": -1}, "segment"),
        ({"min_height": -1}, "min_height"),
        ({"max_height": 0}, "max_height"),
        ({"min_height": 4, "max_height": 3}, "max_height"),
        ({"cxpb": 1.5}, "cxpb"),
        ({"mutpb": -0.1}, "mutpb"),
        ({"const_range": [1.0, -1.0]}, "const_range"),
        ({"const_range": "wide"}, "const_range"),
        ({"features": "actions"}, "features"),
        ({"inherit_policy": "maybe"}, "inherit_policy"),  # ("yes" is true, as in YAML)
    ],
)
def test_bad_settings_name_the_key(options, key):
    with pytest.raises(ValueError, match=rf"baselines\.lisr\.{key}="):
        baselines.config("lisr", options)


def test_settings_defaults_and_unknown_key():
    cfg = baselines.config("lisr", {"const_range": [-2, 2]})
    assert cfg.const_range == (-2.0, 2.0)
    assert (cfg.pop, cfg.elites, cfg.tournament, cfg.max_height, cfg.segment) == (5, 1, 3, 3, 0)
    with pytest.raises(ValueError, match=r"unknown key baselines\.lisr\.popsize; accepted: \["):
        baselines.config("lisr", {"popsize": 3})


def test_trees_read_the_observation_features():
    cart = tasks.get("cartpole")
    obs = lisr.tree_features(cart)
    assert set(obs) == set(cart.obs_names) | {f"prev_{n}" for n in cart.obs_names}
    assert "action_left" not in obs and "action_left" in lisr.tree_features(cart, "all")
    pend = tasks.get("inverted_pendulum")
    assert set(lisr.tree_features(pend)) == {"slider", "hinge", "slider_vel", "hinge_vel"}  # no healthy_reward
    assert lisr.tree_features(pend, "all") == pend.features


def _member(task, expr, seed=0, cfg=TINY):
    learner = PPOLearner(task, "original", cfg, seed, keep_features=True)
    feats = lisr.tree_features(task)
    prog = RewardProgram.from_string(expr, feats)
    m = lisr._Member(learner, prog.tree, prog)
    learner.reward_hook = m.hook
    return m


def test_the_tree_reward_is_what_ppo_trains_on():
    task = tasks.get("cartpole")
    m = _member(task, "mul(pole_angle, -3.0)")
    seen = []

    def spy(batch):
        m.hook(batch)
        seen.append(batch.clone())

    m.learner.reward_hook = spy
    m.learner.run(256)
    m.learner.close()
    nxt = seen[0]["next"]
    expected = -3.0 * nxt["features", "pole_angle"].float()
    torch.testing.assert_close(nxt["reward"].squeeze(-1), expected)
    assert not torch.allclose(nxt["reward"], nxt["original_reward"])  # cartpole's own reward is 1 per step
    # the recorded returns are the tree's; the original ones (what fitness reads) stay the env's own
    res = m.learner.result
    assert res.train_original_returns and all(float(r).is_integer() for r in res.train_original_returns)
    assert res.train_returns != res.train_original_returns
    assert m.partial == pytest.approx(float(nxt["episode_original_return"][:, -1].mean()))


def test_fitness_is_the_mean_original_return_of_the_segment():
    task = tasks.get("cartpole")
    m = _member(task, "pole_angle")
    m.learner.run(512)
    res = m.learner.result
    first = res.train_original_returns[:]
    assert m.close_segment() == pytest.approx(np.mean(first))
    m.learner.run(256)
    assert m.close_segment() == pytest.approx(np.mean(res.train_original_returns[len(first) :]))
    assert m.record.frames == 768 and len(m.record.curve) == 3
    assert m.record.train_original_returns == res.train_original_returns
    # no episode finished since the last segment: the running episodes' returns so far
    m.marks = (len(res.train_fitness), len(res.curve))
    m.partial = 12.5
    assert m.close_segment() == 12.5
    m.learner.close()


def test_selection_keeps_elites_and_takes_tournament_winners():
    cfg = lisr.Config(pop=4, elites=2, tournament=4)
    elites, slots = lisr._select([1.0, 7.0, float("nan"), 3.0], cfg, random.Random(0))
    assert elites == [1, 3]
    assert slots == [(0, 1), (2, 1)]  # a full tournament always returns the best; NaN ranks last
    cfg = lisr.Config(pop=5, elites=1, tournament=2)
    rng = random.Random(1)
    parents = [p for _ in range(200) for _, p in lisr._select([5.0, 4.0, 3.0, 2.0, 1.0], cfg, rng)[1]]
    assert 4 not in parents and parents.count(0) > parents.count(3)  # the worst never wins a tournament of 2


def test_breeding_respects_the_height_limit_and_probabilities():
    feats = lisr.tree_features(tasks.get("inverted_pendulum"))
    cfg = lisr.Config(max_height=3)
    tb = make_toolbox(make_pset(feats), GPConfig(min_height=1, max_height=3, mut_max_height=2, max_tree_height=3))
    rng = random.Random(0)
    trees = [lisr._with_rng(rng, tb.individual) for _ in range(20)]
    children = [lisr._with_rng(rng, lisr._breed, tb, a, b, cfg) for a, b in itertools.pairwise(trees)]
    assert all(c.height <= 3 for c in children)
    assert sum(str(c) != str(a) for c, a in zip(children, trees, strict=False)) >= 15  # variation does something
    keep = lisr.Config(cxpb=0.0, mutpb=0.0)
    clone = lisr._with_rng(rng, lisr._breed, tb, trees[0], trees[1], keep)
    assert str(clone) == str(trees[0]) and clone is not trees[0]
    # the swap leaves the global random untouched
    state = random.getstate()
    lisr._with_rng(rng, lisr._breed, tb, trees[0], trees[1], cfg)
    assert random.getstate() == state


@pytest.mark.parametrize("inherit", [True, False])
def test_replaced_members_copy_the_winners_policy(inherit):
    task = tasks.get("cartpole")
    feats = lisr.tree_features(task)
    members = [_member(task, "pole_angle", seed=0), _member(task, "add(cart_position, 0.5)", seed=1)]
    for m in members:
        m.learner.run(256)
        m.close_segment()
    cfg = lisr.Config(pop=2, elites=1, tournament=2, inherit_policy=inherit)
    tb = make_toolbox(make_pset(feats), GPConfig(min_height=1, max_height=3, mut_max_height=2, max_tree_height=3))
    before = [m.learner.state_dict()["model"]["policy_body"] for m in members]
    bred = lisr._next_generation(members, [1.0, 9.0], cfg, tb, random.Random(0), feats)
    assert bred == [(0, 1, 1)]
    assert str(members[1].program) == "add(cart_position, 0.5)"  # the elite is untouched
    assert members[0].program.height <= 3 and str(members[0].tree) == str(members[0].program)
    after = members[0].learner.state_dict()["model"]["policy_body"]
    source = before[1] if inherit else before[0]
    for k in after:
        torch.testing.assert_close(after[k], source[k])
    own = members[0].learner.result.train_fitness
    lineage = members[1].record.train_fitness if inherit else own
    assert members[0].record.train_fitness == lineage and own != members[1].record.train_fitness
    assert members[0].record.curve is not members[1].record.curve  # a copy: the lineages diverge from here
    for m in members:
        m.learner.close()


def _run(task, seed=0, **opts):
    return baselines.train("lisr", task, TINY, seed, {"pop": 2, "segment": 512, **opts})


def test_end_to_end_cartpole_is_deterministic_and_returns_the_champion():
    task = tasks.get("cartpole")
    res = _run(task, seed=3)
    info = res.info
    assert res.reward.kind == "program" and str(res.reward.program) == info["best_program"]
    assert set(res.reward.program.features) == set(lisr.tree_features(task))
    assert res.search_frames == 2 * TINY.frames and res.trained.frames == TINY.frames
    assert info["generations"] == 2 == len(info["history"]) and info["segment_frames"] == 512
    final = info["history"][-1]["fitness"]
    assert info["best_fitness"] == max(final) == final[info["best_member"]]
    assert info["history"][-1]["programs"][info["best_member"]] == info["best_program"]
    assert [row[0] for row in res.trained.curve] == [256, 512, 768, 1024]  # the lineage covers algo.frames
    json.dumps(info)
    again = _run(task, seed=3)
    assert again.info["history"] == info["history"] and again.trained.train_fitness == res.trained.train_fitness
    # evaluation reports returns under the learned program (what the TAC correlates with M)
    ev = evaluate(task, res.reward, res.trained.model, 4)
    assert len(ev["return"]) == 4 and ev["return"] != ev["original_return"]


def test_end_to_end_inverted_pendulum_default_segment():
    task = tasks.get("inverted_pendulum")
    res = _run(task, seed=1, segment=0, inherit_policy=False)
    # one episode horizon per sub-env (4 * 1000 frames) is beyond the whole budget: one generation
    assert res.info["generations"] == 1 and res.info["segment_frames"] == 4096
    assert set(res.reward.program.used_features) <= {"slider", "hinge", "slider_vel", "hinge_vel"}
    assert all(math.isfinite(f) for f in res.info["history"][0]["fitness"])
    assert res.trained.model is not None and res.trained.frames == TINY.frames
