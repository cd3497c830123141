"""The config reference page, generated at build time from the schema dataclasses (an mkdocs hook).

Every key of every group comes from the dataclasses themselves: the groups are discovered from
the recipes' schemas (:data:`revolverl.api.config.SCHEMAS`, and the book's
:data:`revolverl.api.result_config.BOOK_SCHEMAS`): each field whose type is a dataclass
is a group, nested dataclasses are its sub-groups, ``algo`` is one group per registered learner
(:data:`revolverl.rl.ALGOS`) and ``baselines`` one per registered baseline
(:data:`revolverl.baselines.BASELINES`). The other fields of a schema are its recipe's top-level
keys. Each key's default is the field's default and its description the entry of its name in the
``Attributes:`` section of the class's Google-style docstring (or a base class's), so the page
cannot drift from the code. ``tests/test_docs.py`` checks that every field has an entry.

The page ``docs/reference/config.md`` holds the marker ``<!-- config-reference -->``;
:func:`on_page_markdown` replaces it with :func:`render`'s tables.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
MARKER = "<!-- config-reference -->"
TASKS_MARKER = "<!-- task-reference -->"

__all__ = [
    "MARKER",
    "TASKS_MARKER",
    "Group",
    "attributes",
    "groups",
    "missing_attributes",
    "on_page_markdown",
    "render",
]


@dataclass(frozen=True)
class Group:
    """One table of the reference: a config group (or sub-group) and the dataclass that is its schema.

    Attributes:
        path: the keys' prefix on the command line (``gp``, ``gp.shape``, ``algo``,
            ``baselines.lisr``); empty for a recipe's top-level keys.
        cls: the schema dataclass.
        title: the section heading.
        recipes: the recipes whose config holds it (``evolve``, ``compare``, ``train``, ...).
        depth: 0 for a group, 1 for its sub-groups, and so on.
        extra: rows of keys that are no dataclass field (``algo.name``), as (key, type, default, description).
    """

    path: str
    cls: type
    title: str
    recipes: tuple[str, ...]
    depth: int = 0
    extra: tuple[tuple[str, str, str, str], ...] = ()


# ---------------------------------------------------------------------------------------------
# docstrings


def parse_attributes(doc: str | None) -> dict[str, str]:
    """The entries of a Google-style docstring's ``Attributes:`` section, by field name.

    A combined entry (``cxpb, mutpb: ...``) gives each of its names the same description;
    continuation lines (indented deeper than the entry) are joined to it.

    Examples:
        >>> entries = parse_attributes('''Settings.
        ...
        ...     Attributes:
        ...         pop: population size.
        ...         cxpb, mutpb: crossover and
        ...             mutation probabilities.
        ...
        ...     Raises:
        ...         ValueError: never.
        ...     ''')
        >>> entries["pop"], entries["mutpb"]
        ('population size.', 'crossover and mutation probabilities.')
        >>> sorted(entries)
        ['cxpb', 'mutpb', 'pop']
    """
    if not doc:
        return {}
    lines = inspect.cleandoc(doc).splitlines()
    out: dict[str, str] = {}
    start = next((i for i, line in enumerate(lines) if line.strip() == "Attributes:"), None)
    if start is None:
        return out
    head_indent = len(lines[start]) - len(lines[start].lstrip())
    entry_indent: int | None = None
    names: list[str] = []
    for line in lines[start + 1 :]:
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        if indent <= head_indent:
            break  # the next section
        if entry_indent is None:
            entry_indent = indent
        match = re.match(r"([\w, ]+?)\s*(\([^)]*\))?:\s*(.*)$", line.strip()) if indent == entry_indent else None
        if match:
            names = [n.strip() for n in match.group(1).split(",") if n.strip()]
            for n in names:
                out[n] = match.group(3).strip()
        elif names:
            for n in names:
                out[n] = f"{out[n]} {line.strip()}".strip()
    return out


def attributes(cls: type) -> dict[str, str]:
    """The ``Attributes:`` entries of ``cls`` and of its base classes (a subclass's entry wins)."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object:
            continue
        out.update(parse_attributes(klass.__dict__.get("__doc__")))
    return out


def _hints(cls: type) -> dict[str, Any]:
    try:
        return typing.get_type_hints(cls)
    except Exception:  # an annotation this interpreter cannot evaluate: treat every field as a leaf
        return {}


def subgroup(cls: type, name: str) -> type | None:
    """The dataclass a field of ``cls`` holds (``gp.shape`` -> ``GPConfig``, ``env.task`` -> ``TaskSpec``), if any."""
    hint = _hints(cls).get(name)
    if hint is None:
        return None
    union = isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union
    candidates = typing.get_args(hint) if union else (hint,)
    return next((c for c in candidates if isinstance(c, type) and dataclasses.is_dataclass(c)), None)


def missing_attributes(cls: type, skip: frozenset[str] = frozenset()) -> list[str]:
    """The fields of ``cls`` that hold a value (not a sub-group) and have no ``Attributes:`` entry.

    A field that holds a dataclass is documented by that class's own docstring, and ``skip`` names
    fields documented elsewhere (a recipe schema's groups); every other field needs an entry.
    """
    documented = attributes(cls)
    return [
        f.name
        for f in dataclasses.fields(cls)
        if f.name not in documented and f.name not in skip and subgroup(cls, f.name) is None
    ]


# ---------------------------------------------------------------------------------------------
# the groups, discovered from the schemas

REGISTRY_GROUPS = ("algo", "baselines")  # schema fields whose value is one dataclass per registered name


def recipe_name(schema: type) -> str:
    """``EvolveConfig`` -> ``evolve``: the recipe a schema configures."""
    return schema.__name__.removesuffix("Config").lower()


def _learners() -> list[tuple[str, type]]:
    from revolverl.rl import ALGOS

    return [(name, learner.config) for name, learner in ALGOS.items()]


def _baselines() -> list[tuple[str, type]]:
    from revolverl.baselines import BASELINES

    return [(name, importlib.import_module(module).Config) for name, module in BASELINES.items()]


def _with_subgroups(path: str, cls: type, title: str, recipes: tuple[str, ...], depth: int, extra=()) -> list[Group]:
    out = [Group(path, cls, title, recipes, depth, tuple(extra))]
    for f in dataclasses.fields(cls):
        sub = subgroup(cls, f.name)
        if sub is not None:
            key = f"{path}.{f.name}"
            out += _with_subgroups(key, sub, f"`{key}`", recipes, depth + 1)
    return out


def groups() -> list[Group]:
    """Every group of every recipe schema, in schema order, each once (with every recipe that holds it).

    The recipes' top-level keys come first, one :class:`Group` per recipe with an empty ``path``.
    """
    from revolverl.api.config import SCHEMAS
    from revolverl.api.result_config import BOOK_SCHEMAS

    top: list[Group] = []
    found: dict[str, tuple[type | None, list[str]]] = {}  # path -> (dataclass or None for registries, recipes)
    for schema in (*SCHEMAS, *BOOK_SCHEMAS):
        recipe = recipe_name(schema)
        top.append(Group("", schema, f"`{recipe}`", (recipe,)))
        for f in dataclasses.fields(schema):
            cls = subgroup(schema, f.name)
            if cls is None and f.name not in REGISTRY_GROUPS:
                continue
            found.setdefault(f.name, (cls, []))[1].append(recipe)
    out = list(top)
    for name, (cls, recipes) in found.items():
        recipes = tuple(recipes)
        if name == "algo":
            for learner, config in _learners():
                row = (f"{name}.name", "str", _value(learner), f"the learner (``algo={learner}`` picks it).")
                out += _with_subgroups(name, config, f"`algo={learner}`", recipes, 0, [row])
        elif name == "baselines":
            for baseline, config in _baselines():
                out += _with_subgroups(f"{name}.{baseline}", config, f"`{name}.{baseline}`", recipes, 0)
        else:
            out += _with_subgroups(name, cls, f"`{name}`", recipes, 0)
    return out


def group_fields(group: Group) -> list[dataclasses.Field]:
    """The fields of a group that are its keys (a recipe schema's groups left out)."""
    fields = dataclasses.fields(group.cls)
    if group.path:
        return list(fields)
    return [f for f in fields if f.name not in REGISTRY_GROUPS and subgroup(group.cls, f.name) is None]


# ---------------------------------------------------------------------------------------------
# rendering


def _value(v: Any) -> str:
    """A default as it is written in YAML or on the command line."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"' if v == "" or v != v.strip() else v
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_value(x)}" for k, x in v.items()) + "}"
    return repr(v)


def default_of(f: dataclasses.Field) -> Any:
    """A field's default (its factory called); ``dataclasses.MISSING`` when it has none."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _type(f: dataclasses.Field) -> str:
    t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return t.replace("typing.", "")


_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|obj|exc):`(~?)([^`]+)`")


def markdown_text(text: str) -> str:
    """A docstring's reST-isms as Markdown, safe inside a table cell.

    Examples:
        >>> markdown_text("``full`` or ``halving``; see :class:`~revolverl.evaluation.Fidelity` | x")
        '`full` or `halving`; see `Fidelity` &#124; x'
    """
    text = _ROLE.sub(lambda m: f"``{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}``", text)
    text = text.replace("``", "`")
    return text.replace("|", "&#124;")


def _code(text: str) -> str:
    """A code span that holds ``text`` literally, also inside a table cell."""
    return "<code>" + text.replace("&", "&amp;").replace("<", "&lt;").replace("|", "&#124;") + "</code>"


def _rows(group: Group) -> list[str]:
    docs = attributes(group.cls)
    rows = ["| key | type | default | description |", "| --- | --- | --- | --- |"]
    for key, typ, default, desc in group.extra:
        rows.append(f"| {_code(key)} | {_code(typ)} | {_code(default)} | {markdown_text(desc)} |")
    for f in group_fields(group):
        key = f"{group.path}.{f.name}" if group.path else f.name
        sub = subgroup(group.cls, f.name)
        desc = docs.get(f.name, "")
        default = default_of(f)
        if sub is not None:
            desc = desc or (inspect.getdoc(sub) or "").splitlines()[0]
            shown = "null" if default is None else "(the keys below)"
            desc = f"{desc} Keys: [`{key}.*`](#{_anchor(key)})."
        else:
            shown = "(required)" if default is dataclasses.MISSING else _value(default)
        default_cell = shown if shown.startswith("(") else _code(shown)
        rows.append(f"| {_code(key)} | {_code(_type(f))} | {default_cell} | {markdown_text(desc)} |")
    return rows


def _anchor(path: str) -> str:
    return "key-" + path.replace(".", "-").replace("_", "-")


def _summary(cls: type) -> str:
    doc = inspect.getdoc(cls) or ""
    paragraph = doc.split("\n\n")[0]
    return markdown_text(" ".join(paragraph.split()))


def _options(group: str) -> list[str]:
    """The files of ``conf/<group>/`` (what ``<group>=<name>`` can pick)."""
    folder = ROOT / "conf" / group
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def render() -> str:
    """The reference's Markdown: one table per group and sub-group, and the recipes' top-level keys."""
    out: list[str] = []
    all_groups = groups()
    recipes = [g for g in all_groups if not g.path]
    out += ["## Top-level keys", ""]
    out += [
        "Keys that belong to no group, set as `key=value` (`seed=3`). Each recipe's schema is a dataclass "
        "of `revolverl.api.config`; its groups are the sections below.",
        "",
    ]
    for g in recipes:
        out += [f"### {g.title}", "", f"Schema: `{g.cls.__module__}.{g.cls.__qualname__}`. {_summary(g.cls)}", ""]
        out += [*_rows(g), ""]
    seen: set[str] = set()
    for g in all_groups:
        if not g.path:
            continue
        top = g.path.split(".")[0]
        registry = top in REGISTRY_GROUPS
        if top not in seen:
            seen.add(top)
            used = ", ".join(f"`{r}`" for r in g.recipes)
            out += [f"## `{top}` {{ #{_anchor(top)} }}", "", f"Used by: {used}."]
            options = _options(top)
            if options:
                out += ["", f"Options (`conf/{top}/`): " + ", ".join(f"`{top}={o}`" for o in options) + "."]
            out += [""]
        if g.depth or registry:
            anchor = _anchor(g.path if g.depth or top != "algo" else f"algo.{g.extra[0][2]}")
            out += [f"{'#' * (2 + g.depth + registry)} {g.title} {{ #{anchor} }}", ""]
        out += [f"Schema: `{g.cls.__module__}.{g.cls.__qualname__}`. {_summary(g.cls)}", ""]
        out += [*_rows(g), ""]
    out += _experiments()
    return "\n".join(out)


def _leaves(node: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """``(dotted key, value)`` of every leaf of nested dicts."""
    if isinstance(node, dict) and node:
        return [leaf for k, v in node.items() for leaf in _leaves(v, f"{prefix}.{k}" if prefix else str(k))]
    return [(prefix, node)]


def _experiments() -> list[str]:
    """What each ``conf/experiment/<name>.yaml`` sets: a preset over the groups' keys, with no schema of its own."""
    from omegaconf import OmegaConf

    files = sorted((ROOT / "conf" / "experiment").glob("*.yaml"))
    if not files:
        return []
    out = [f"## `experiment` {{ #{_anchor('experiment')} }}", "",
           "Presets over the keys above (no schema of their own): what each file sets.", ""]  # fmt: skip
    for path in files:
        data = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
        data.pop("defaults", None)
        leaves = _leaves(data)
        out += [f"### `experiment={path.stem}` {{ #{_anchor('experiment.' + path.stem)} }}", "",
                "| key | value |", "| --- | --- |"]  # fmt: skip
        out += [f"| {_code(k)} | {_code(_value(v))} |" for k, v in leaves]
        out += [""]
    return out


def _config_tasks() -> list[Any]:
    """The tasks that ``conf/env/*.yaml`` define in config alone (``env.task``)."""
    from omegaconf import OmegaConf

    from revolverl import tasks

    out = []
    for path in sorted((ROOT / "conf" / "env").glob("*.yaml")):
        if OmegaConf.select(OmegaConf.load(path), "env.task") is not None:
            out.append(tasks.load(str(path)))
    return out


def _unit(metric) -> str:
    return f", in {markdown_text(metric.unit)}" if metric.unit else ""


def render_tasks() -> str:
    """The task reference: every registered task and every task ``conf/env/`` defines, with M and features."""
    from revolverl import tasks

    listed = [tasks.get(name) for name in tasks.names()] + _config_tasks()
    rows = ["| `env=` | gymnasium | time limit | end-goal metric M of one episode | features |",
            "| --- | --- | --- | --- | --- |"]  # fmt: skip
    sections = []
    for task in listed:
        env_id = task.env_id if isinstance(task.env_id, str) else f"`{task.env_id.__name__}` (in the package)"
        rows.append(f"| [`{task.name}`](#task-{task.name.replace('_', '-')}) | {env_id} | {task.max_episode_steps} | "
                    f"{markdown_text(task.metric.description)} | {len(task.features)} |")  # fmt: skip
        low, high = task.metric.bounds
        bounds = "unbounded" if low is None and high is None else f"[{_value(low)}, {_value(high)}]"
        feats = ", ".join(f"`{n}` ({t.__name__})" for n, t in task.features.items())
        sections += [
            f"### `{task.name}` {{ #task-{task.name.replace('_', '-')} }}",
            "",
            f"M: {markdown_text(task.metric.description)} (aggregated by `{task.metric.mode}`, scale "
            f"{_value(task.metric.scale)}, range {bounds}{_unit(task.metric)}).",
            "",
            *[
                f"Reported beside M: `{n}`, {markdown_text(m.description)} (aggregated by `{m.mode}`{_unit(m)}).\n"
                for n, m in task.reported.items()
            ],
            f"Features ({len(task.features)}): {feats}.",
            "",
        ]
    return "\n".join([*rows, "", *sections])


def on_config(config: Any, **kwargs: Any) -> Any:
    """The mkdocs hook: snippets (``bench/README.md``) come from the repository root, wherever mkdocs runs."""
    snippets = config.mdx_configs.get("pymdownx.snippets")
    if snippets is not None:
        snippets["base_path"] = [str(ROOT)]
    return config


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any, **kwargs: Any) -> str:
    """The mkdocs hook: :func:`render` in place of :data:`MARKER`, :func:`render_tasks` of :data:`TASKS_MARKER`."""
    if MARKER in markdown:
        markdown = markdown.replace(MARKER, render())
    if TASKS_MARKER in markdown:
        markdown = markdown.replace(TASKS_MARKER, render_tasks())
    return markdown
