"""The one registry type: lookup, duplicate names, the error for an unknown name."""

import pytest

from revolverl.runtime import Registry


def test_register_get_and_names():
    reg = Registry[int]("thing")
    reg.register("b", 2)

    @reg.register("a")
    def make():
        return 1

    assert reg.get("a") is make and reg.get("b") == 2
    assert reg.names() == ["a", "b"] and list(reg) == ["a", "b"] and len(reg) == 2
    assert "a" in reg and "c" not in reg
    assert reg.items() == [("a", make), ("b", 2)]


def test_unknown_name_lists_the_accepted_ones():
    reg = Registry[int]("algo")
    reg.register("ppo", 1)
    reg.register("dqn", 2)
    with pytest.raises(ValueError, match=r"^unknown algo 'sac'; accepted: \['dqn', 'ppo'\]$"):
        reg.get("sac")
    with pytest.raises(ValueError, match=r"unknown algo \['x'\]"):
        reg.get(["x"])  # an unhashable value from a config is a bad name too


def test_a_name_registers_once():
    reg = Registry[int]("env")
    reg.register("taxi", 1)
    with pytest.raises(ValueError, match="env 'taxi' is registered twice"):
        reg.register("taxi", 2)
    assert reg.get("taxi") == 1
