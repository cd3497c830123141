import random

import pytest

from revolverl.gp import GPConfig, RewardProgram, make_pset, make_toolbox
from tests.conftest import SCHEMAS


@pytest.mark.parametrize("schema", sorted(SCHEMAS))
def test_thousand_trees_per_schema(schema):
    features = SCHEMAS[schema]
    cfg = GPConfig(min_height=1, max_height=5)
    tb = make_toolbox(make_pset(features), cfg)
    random.seed(0)
    heights = set()
    for _ in range(1000):
        ind = tb.individual()
        assert cfg.min_height <= ind.height <= cfg.max_height
        heights.add(ind.height)
        p = RewardProgram(ind, features)
        assert RewardProgram.from_string(str(p), features) == p
    assert len(heights) >= 3  # half-and-half gives a spread of heights


@pytest.mark.parametrize("schema", ["mixed", "single"])
def test_variation_respects_static_height_limit(schema):
    features = SCHEMAS[schema]
    cfg = GPConfig(min_height=2, max_height=6, max_tree_height=8)
    tb = make_toolbox(make_pset(features), cfg)
    random.seed(1)
    pop = tb.population(n=40)
    for i in range(1000):
        a, b = random.sample(range(len(pop)), 2)
        c1, c2 = tb.mate(tb.clone(pop[a]), tb.clone(pop[b]))
        (m,) = tb.mutate(tb.clone(pop[i % len(pop)]))
        for child in (c1, c2, m):
            assert child.height <= cfg.max_tree_height
            RewardProgram.from_string(str(child), features)  # still well typed
        pop[a], pop[b], pop[i % len(pop)] = c1, c2, m
    assert max(ind.height for ind in pop) > cfg.max_height  # the limit, not luck, kept them in


def test_bad_gp_config():
    with pytest.raises(ValueError, match="min_height=5, max_height=2"):
        GPConfig(min_height=5, max_height=2)
    with pytest.raises(ValueError, match="max_tree_height=3"):
        GPConfig(max_height=4, max_tree_height=3)
