"""The one check of a config group: OmegaConf structured configs from the group's dataclass.

Every group of ``conf/`` has one dataclass (its schema, its defaults, each field documented
where it is declared). :func:`structured` merges plain data into the schema, so unknown keys
and wrong types are refused here, in one way, with one message that names the key and what is
accepted; the dataclass's own ``__post_init__`` then checks values. Tuples come back as tuples.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import ConfigKeyError, OmegaConfBaseException, ValidationError

C = TypeVar("C")


def _unfreeze(node: Any) -> None:
    # a frozen dataclass (and every tuple field) makes a read-only node; the merge must write it
    node._set_flag("readonly", False)
    if isinstance(node, DictConfig):
        for k in node:
            _unfreeze(node._get_node(k))
    elif isinstance(node, ListConfig):
        for i in range(len(node)):
            _unfreeze(node._get_node(i))


def _group(tp: Any) -> Any:
    """The dataclass of a group field, an optional one (``Spec | None``) included; else ``tp``."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if (
        typing.get_origin(tp) in (typing.Union, types.UnionType)
        and len(args) == 1
        and dataclasses.is_dataclass(args[0])
    ):
        return args[0]
    return tp


def _schema_at(cls: type, path: str) -> type | None:
    """The dataclass at dotted ``path`` under ``cls`` (the one an unknown key was met in)."""
    for part in [p for p in path.split(".") if p]:
        hints = typing.get_type_hints(cls)
        if part not in hints or not dataclasses.is_dataclass(_group(hints[part])):
            return None
        cls = _group(hints[part])
    return cls


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is not None:
        return (
            getattr(origin, "__name__", str(origin))
            + " of "
            + ", ".join(_type_name(a) for a in typing.get_args(tp) if a is not Ellipsis)
        )
    return {type(None): "null", int: "an integer", float: "a number", bool: "true/false", str: "a string"}.get(
        tp, getattr(tp, "__name__", str(tp))
    )


def _field_type(cls: type, full_key: str) -> Any:
    tp: Any = cls
    for part in [p for p in full_key.replace("[", ".[").split(".") if p]:
        if part.startswith("["):  # an item of a list or tuple field: its element type
            args = [a for a in typing.get_args(tp) if a is not Ellipsis]
            tp = args[0] if args else None
        elif dataclasses.is_dataclass(_group(tp)):
            tp = typing.get_type_hints(_group(tp)).get(part)
        else:
            return None
    return tp


def _tuples(obj: Any) -> Any:
    # OmegaConf gives lists for tuple fields: give the dataclass its declared types back
    if not dataclasses.is_dataclass(obj):
        return obj
    hints = typing.get_type_hints(type(obj))
    changes = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            changes[f.name] = _tuples(value)
        elif isinstance(value, list) and typing.get_origin(hints.get(f.name)) is tuple:
            changes[f.name] = tuple(value)
    return dataclasses.replace(obj, **changes) if changes else obj


def structured(cls: type[C], data: Mapping[str, Any] | None, prefix: str) -> C:
    """An instance of the schema ``cls`` from plain data (a dict, or a ``DictConfig`` group).

    Args:
        cls: the group's dataclass.
        data: the group's keys; missing ones take the dataclass's defaults.
        prefix: the group's name in messages (``algo``, ``gp``, ...).

    Raises:
        ValueError: an unknown key (the message lists the accepted ones), a value of the wrong
            type (the message names the type), or a value the dataclass refuses.

    Examples:
        >>> from dataclasses import dataclass
        >>> @dataclass
        ... class Fit:
        ...     seeds: int = 10
        >>> structured(Fit, {"seeds": "3"}, "fitness")
        Fit(seeds=3)
        >>> structured(Fit, {"seeds": "many"}, "fitness")
        Traceback (most recent call last):
        ...
        ValueError: fitness.seeds='many' is invalid: must be an integer
        >>> structured(Fit, {"seed": 1}, "fitness")
        Traceback (most recent call last):
        ...
        ValueError: unknown key fitness.seed; accepted: ['seeds']
    """
    if isinstance(data, DictConfig):
        data = OmegaConf.to_container(data, resolve=True)
    if data is not None and not isinstance(data, Mapping):
        raise ValueError(f"{prefix}={data!r} is invalid: must be a mapping of {sorted(_names(cls))}")
    _check_groups(cls, data or {}, prefix)
    schema = OmegaConf.structured(cls)
    _unfreeze(schema)
    try:
        merged = OmegaConf.merge(schema, dict(data or {}))
        obj = OmegaConf.to_object(merged)
    except ConfigKeyError as err:
        path = str(err.full_key or err.key or "")
        where = path.rpartition(".")[0]
        inner = _schema_at(cls, where) or cls
        raise ValueError(f"unknown key {_join(prefix, path)}; accepted: {sorted(_names(inner))}") from None
    except ValidationError as err:
        path = str(err.full_key or err.key or "")
        if not path:
            raise ValueError(f"{prefix or 'config'}: {err.msg.splitlines()[0]}") from None
        tp = _field_type(cls, path)
        what = f"must be {_type_name(tp)}" if tp is not None else err.msg.splitlines()[0]
        found, value = _value_at(data or {}, path)
        shown = f"={value!r}" if found else ""
        raise ValueError(f"{_join(prefix, path)}{shown} is invalid: {what}") from None
    except OmegaConfBaseException as err:
        raise ValueError(f"{prefix or 'config'}: {str(err).splitlines()[0]}") from None
    return _tuples(obj)


def check_value(ok: bool, key: str, value: Any, must: str) -> None:
    """The one error of a bad setting value, unless ``ok``: ``<key>=<value> is invalid: must be <must>``.

    Examples:
        >>> check_value(3 >= 1, "evaluator.batch", 3, "an integer >= 1")
        >>> check_value(0 >= 1, "evaluator.batch", 0, "an integer >= 1")
        Traceback (most recent call last):
        ...
        ValueError: evaluator.batch=0 is invalid: must be an integer >= 1
    """
    if not ok:
        raise ValueError(f"{key}={value!r} is invalid: must be {must}")


def check_values(prefix: str, obj: Any, rules: Mapping[str, tuple[bool, str]]) -> None:
    """:func:`check_value` of each ``field: (ok, must)`` of the settings ``obj``, in order; the first bad one raises.

    Examples:
        >>> from types import SimpleNamespace
        >>> cfg = SimpleNamespace(lr=3e-4, gamma=1.5)
        >>> check_values("algo", cfg, {"lr": (cfg.lr > 0, "positive"), "gamma": (0 < cfg.gamma <= 1, "in (0, 1]")})
        Traceback (most recent call last):
        ...
        ValueError: algo.gamma=1.5 is invalid: must be in (0, 1]
    """
    for key, (ok, must) in rules.items():
        check_value(ok, f"{prefix}.{key}" if prefix else key, getattr(obj, key), must)


def plain_data(obj: Any) -> Any:
    """``obj`` as plain data: dataclasses as dicts of their fields and tuples as lists, at every depth
    (what :func:`structured` reads back; journals, ``config.yaml`` and the ``conf/`` defaults).

    Examples:
        >>> @dataclasses.dataclass
        ... class Net:
        ...     hidden: tuple[int, ...] = (64, 64)
        >>> plain_data({"net": Net(), "seeds": (1, 2)})
        {'net': {'hidden': [64, 64]}, 'seeds': [1, 2]}
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain_data(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list | tuple):
        return [plain_data(v) for v in obj]
    if isinstance(obj, dict):
        return {k: plain_data(v) for k, v in obj.items()}
    return obj


def _check_groups(cls: type, data: Mapping[str, Any], prefix: str) -> None:
    # a scalar where the schema has a nested group (``gp.fidelity=halving`` for ``gp.fidelity.kind``):
    # OmegaConf's own message loses the key, so name it here
    hints = typing.get_type_hints(cls)
    for key, value in data.items():
        tp = _group(hints.get(key))
        if tp is None or not dataclasses.is_dataclass(tp) or (value is None and tp is not hints.get(key)):
            continue
        where = _join(prefix, key)
        if not isinstance(value, Mapping):
            fields = _names(tp)
            raise ValueError(f"{where}={value!r} is invalid: a group of {fields} (e.g. {where}.{fields[0]}=...)")
        _check_groups(tp, value, where)


def _value_at(data: Any, path: str) -> tuple[bool, Any]:
    """The value at ``a.b[2]`` in plain data, if it is there."""
    node = data
    for part in [p for p in path.replace("[", ".[").split(".") if p]:
        try:
            node = node[int(part[1:-1])] if part.startswith("[") else node[part]
        except (KeyError, IndexError, TypeError, ValueError):
            return False, None
    return True, node


def _join(prefix: str, path: str) -> str:
    return f"{prefix}.{path}" if prefix else path


def _names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]
