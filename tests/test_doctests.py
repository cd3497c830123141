"""The ``Examples:`` of the public API run as written (tiny mock budgets)."""

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

import revolverl


def _with_examples() -> list[str]:
    """Every module of the package whose source has a doctest (found, not listed: a new one runs by itself)."""
    root = Path(revolverl.__file__).parent
    names = []
    for info in pkgutil.walk_packages([str(root)], prefix="revolverl."):
        path = root.joinpath(*info.name.split(".")[1:])
        source = path / "__init__.py" if info.ispkg else path.with_suffix(".py")
        if ">>> " in source.read_text(encoding="utf-8"):
            names.append(info.name)
    return ["revolverl", *names] if ">>> " in (root / "__init__.py").read_text() else names


MODULES = _with_examples()


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0, result
