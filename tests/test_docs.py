"""The documentation site: every schema field documented, and the generated config reference complete.

The config reference (``docs/reference/config.md``) is rendered at build time by the mkdocs hook
``docs/hooks/config_reference.py`` from the schema dataclasses' ``Attributes:`` sections. These
tests fail when a field has no entry there, and check the rendered page against the configs the
recipes actually compose, so that a key Hydra knows is never missing from the page.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import re
import shlex
import sys
from pathlib import Path

import pytest
from _recipes import ROOT, compose_config
from omegaconf import OmegaConf

HOOK = ROOT / "docs" / "hooks" / "config_reference.py"


def _load_hook():
    spec = importlib.util.spec_from_file_location("config_reference", HOOK)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


ref = _load_hook()


@pytest.fixture(scope="module")
def page() -> str:
    return ref.render()


def listed_keys(markdown: str) -> set[str]:
    """The keys in the first column of the reference's schema tables (the presets of ``experiment`` left out)."""
    schema_tables = markdown.split("## `experiment`", 1)[0]
    return set(re.findall(r"^\| <code>([\w.]+)</code> \|", schema_tables, flags=re.MULTILINE))


def _leaves(node, prefix: str = "") -> list[str]:
    if isinstance(node, dict) and node:
        return [leaf for k, v in node.items() for leaf in _leaves(v, f"{prefix}.{k}" if prefix else str(k))]
    return [prefix]


# ---------------------------------------------------------------------------------------------
# the check itself, on constructed classes


@dataclasses.dataclass
class _Shape:
    """Tree shape.

    Attributes:
        low, high: the heights.
    """

    low: int = 1
    high: int = 4


@dataclasses.dataclass
class _Group:
    """A group with a sub-group and one field left undocumented.

    Attributes:
        pop: population size, on
            two lines.
        shape: the tree shape.

    Raises:
        ValueError: never; ``Raises:`` is another section, not an entry.
    """

    pop: int = 50
    undocumented: float = 0.5
    shape: _Shape = dataclasses.field(default_factory=_Shape)


@dataclasses.dataclass
class _Child(_Group):
    """Inherits its base's entries and adds one.

    Attributes:
        extra: one more key.
    """

    extra: bool = False


def test_parse_attributes_reads_combined_entries_and_continuations():
    entries = ref.parse_attributes(_Group.__doc__)
    assert entries == {"pop": "population size, on two lines.", "shape": "the tree shape."}
    assert ref.parse_attributes(_Shape.__doc__) == {"low": "the heights.", "high": "the heights."}
    assert ref.parse_attributes("No sections at all.") == {}


def test_missing_attributes_names_the_undocumented_field():
    assert ref.missing_attributes(_Group) == ["undocumented"]
    assert ref.missing_attributes(_Shape) == []
    # a base class's entries count for its subclass; a subclass's own undocumented field does not
    assert ref.missing_attributes(_Child) == ["undocumented"]
    # a dataclass without a docstring gets dataclasses' generated one, which documents nothing
    bare = dataclasses.make_dataclass("Bare", [("a", int, 0)])
    assert ref.missing_attributes(bare) == ["a"]


def test_a_field_holding_a_dataclass_is_a_subgroup():
    assert ref.subgroup(_Group, "shape") is _Shape
    assert ref.subgroup(_Group, "pop") is None
    assert ref.missing_attributes(_Group, skip=frozenset({"undocumented"})) == []


# ---------------------------------------------------------------------------------------------
# the package's schemas


def _schema_classes() -> list[type]:
    seen: list[type] = []
    for group in ref.groups():
        if group.cls not in seen:
            seen.append(group.cls)
    return seen


@pytest.mark.parametrize("cls", _schema_classes(), ids=lambda c: f"{c.__module__}.{c.__qualname__}")
def test_every_schema_field_has_an_attributes_entry(cls):
    """A field with no entry in its class's ``Attributes:`` fails here, naming the class and the field."""
    skip = frozenset(ref.REGISTRY_GROUPS)  # a recipe schema's ``algo`` and ``baselines``: one group per name
    missing = ref.missing_attributes(cls, skip=skip)
    assert not missing, f"{cls.__module__}.{cls.__qualname__}: no `Attributes:` entry for {missing}"


def test_groups_are_discovered_from_the_schemas():
    from revolverl.api.config import SCHEMAS
    from revolverl.baselines import BASELINES
    from revolverl.rl import ALGOS

    paths = {g.path for g in ref.groups()}
    for schema in SCHEMAS:
        for f in dataclasses.fields(schema):
            if ref.subgroup(schema, f.name) is not None:
                assert f.name in paths, f"{schema.__name__}.{f.name} is a group but has no table"
    assert {"gp.shape", "gp.fidelity", "env.task", "env.task.metric"} <= paths
    assert {f"baselines.{name}" for name in BASELINES.names()} <= paths
    learners = [g for g in ref.groups() if g.path == "algo"]
    assert sorted(g.extra[0][2] for g in learners) == sorted(ALGOS.names())


def test_reference_lists_every_field_of_every_group(page):
    keys = listed_keys(page)
    for group in ref.groups():
        for f in ref.group_fields(group):
            key = f"{group.path}.{f.name}" if group.path else f.name
            assert key in keys, f"{key} ({group.cls.__qualname__}) is not on the reference page"


@pytest.mark.parametrize(
    ("recipe", "overrides"),
    [
        ("evolve", []),
        ("evolve", ["env=mountain_car_continuous"]),  # env.task.* and env.task.metric.*
        ("compare", ["algo=dqn"]),
        ("compare", []),  # baselines.*
        ("train", ["algo=dqn_sb3"]),
    ],
)
def test_reference_lists_every_key_the_recipes_compose(page, recipe, overrides):
    """Each leaf of a composed config is a key of the page, or lies under one (``env.options.native``)."""
    keys = listed_keys(page)
    cfg = OmegaConf.to_container(compose_config(recipe, overrides), resolve=False)
    for leaf in _leaves(cfg):
        parts = leaf.split(".")
        prefixes = {".".join(parts[:i]) for i in range(1, len(parts) + 1)}
        assert prefixes & keys, f"{recipe} {overrides}: {leaf} is not on the reference page"


def test_reference_shows_defaults_and_descriptions(page):
    from revolverl.api.config import EvaluatorConfig
    from revolverl.gp.evolution import EvolutionConfig

    row = next(line for line in page.splitlines() if line.startswith("| <code>gp.pop</code> |"))
    assert f"<code>{EvolutionConfig().pop}</code>" in row and "population size" in row
    row = next(line for line in page.splitlines() if line.startswith("| <code>evaluator.timeout</code> |"))
    assert "<code>null</code>" in row and "seconds one training may run" in row
    assert EvaluatorConfig().timeout is None
    # every row of a schema table has a description
    for line in page.split("## `experiment`", 1)[0].splitlines():
        if line.startswith("| <code>"):
            assert line.rstrip(" |").split(" | ")[-1].strip(), f"no description: {line}"


def test_the_page_holds_the_marker_and_the_hook_fills_it():
    source = (ROOT / "docs" / "reference" / "config.md").read_text()
    assert ref.MARKER in source
    out = ref.on_page_markdown(source, None, None, None)
    assert ref.MARKER not in out and "| <code>gp.pop</code> |" in out
    assert ref.on_page_markdown("# other page", None, None, None) == "# other page"
    assert "| <code>gp.pop</code> | <code>8</code> |" in out  # experiment=quick's preset, from its file


def test_mkdocs_config_names_the_hook_and_every_page_exists():
    import yaml

    class _Loader(yaml.SafeLoader):
        pass

    _Loader.add_multi_constructor("tag:", lambda loader, suffix, node: None)  # material's !!python tags, if any
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=_Loader)
    assert "docs/hooks/config_reference.py" in config["hooks"]

    def pages(nav):
        for item in nav:
            for value in item.values() if isinstance(item, dict) else [item]:
                yield from pages(value) if isinstance(value, list) else [value]

    for page_path in pages(config["nav"]):
        assert (ROOT / "docs" / page_path).is_file(), page_path
    assert Path(ROOT / "bench" / "README.md").is_file()  # the benchmarks page includes it


def test_the_hook_examples_hold():
    import doctest

    result = doctest.testmod(ref)
    assert result.attempted > 0 and result.failed == 0


def test_task_reference_lists_every_task_and_its_features():
    from revolverl import tasks

    page = ref.render_tasks()
    for name in tasks.names():
        task = tasks.get(name)
        section = page.split(f"### `{name}` ", 1)[1].split("\n### ", 1)[0]
        for feature in task.features:
            assert f"`{feature}`" in section, f"{name}: feature {feature} missing"
    assert "### `mountain_car_continuous` " in page  # a task conf/env/ defines in config alone


# ---------------------------------------------------------------------------------------------
# the commands the pages give


def _main_job_args() -> list[str]:
    """The overrides ``scripts/run.sh`` runs with no arguments."""
    text = (ROOT / "scripts" / "run.sh").read_text()
    return shlex.split(re.search(r"^\s*set -- (.*)$", text, flags=re.MULTILINE).group(1))


def _one_job(arg: str) -> str:
    """A sweep's override as its first job's (``seed=0,1,2`` -> ``seed=0``); lists and quoted values stay."""
    key, sep, value = arg.partition("=")
    if sep and "," in value and not value.startswith(("[", "'", '"')):
        return f"{key}={value.split(',')[0]}"
    return arg


def _page_commands() -> list[tuple[str, str, list[str]]]:
    """(where, recipe, overrides) of every ``recipes/{evolve,train,compare}.py`` and ``scripts/run.sh``
    line in the pages' bash blocks (the committed results' own folders left out)."""
    out = []
    for page in sorted((ROOT / "docs").rglob("*.md")):
        rel = page.relative_to(ROOT / "docs")
        if rel.parts[0] in ("results", "examples"):
            continue
        for block in re.findall(r"```bash\n(.*?)```", page.read_text(), flags=re.DOTALL):
            for line in block.replace("\\\n", " ").splitlines():
                found = re.search(r"(?:recipes/(evolve|train|compare)\.py|scripts/run\.sh)(.*)", line.split("  #")[0])
                if not found:
                    continue
                args = shlex.split(re.sub(r"<[^>]*>", "x", found.group(2)))  # placeholders: <run>, <head>
                if any(a.startswith("--") for a in args):
                    continue  # --config-dir: a folder of the reader's own
                if found.group(1) is None and not args:
                    args = _main_job_args()
                args = [_one_job(a) for a in args if a != "-m" and not a.startswith(("hydra/", "hydra."))]
                out.append((f"{rel}: {line.strip()[:80]}", found.group(1) or "evolve", args))
    return out


@pytest.mark.parametrize(("where", "recipe", "args"), _page_commands(), ids=lambda x: x if isinstance(x, str) else "")
def test_the_pages_commands_compose_and_load(where, recipe, args):
    """Every command a page gives is a config its recipe accepts: the keys exist and the values check."""
    import torch

    from revolverl.api import config

    if not torch.cuda.is_available():
        args = [a for a in args if a != "algo.device=cuda"]  # the GPU page's command, on a CPU machine
    schema = {"evolve": config.EvolveConfig, "compare": config.CompareConfig, "train": config.TrainConfig}[recipe]
    config.load(schema, compose_config(recipe, args))
