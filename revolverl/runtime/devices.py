"""The torch devices of this machine, and the one check of a configured device."""

from __future__ import annotations

import torch


def available_devices() -> list[str]:
    """The devices a config may name here: ``cpu``, then ``cuda``/``cuda:i`` and ``mps`` where present."""
    out = ["cpu"]
    if torch.cuda.is_available():
        out += ["cuda", *(f"cuda:{i}" for i in range(torch.cuda.device_count()))]
    mps = getattr(torch.backends, "mps", None)
    if mps is not None and mps.is_available():
        out.append("mps")
    return out


def check_device(name: str, key: str = "algo.device") -> None:
    """Raise one clear ``ValueError`` when ``name`` is not a device of this machine.

    Examples:
        >>> check_device("cpu")
        >>> check_device("tpu")
        Traceback (most recent call last):
        ...
        ValueError: algo.device='tpu' is not a device of this machine; accepted: ['cpu'...]
    """
    accepted = available_devices()
    try:
        dev = torch.device(name)
    except (RuntimeError, TypeError):
        dev = None
    ok = dev is not None and (
        dev.type == "cpu"
        or (dev.type == "cuda" and torch.cuda.is_available() and (dev.index or 0) < torch.cuda.device_count())
        or (dev.type == "mps" and "mps" in accepted)
    )
    if not ok:
        raise ValueError(f"{key}={name!r} is not a device of this machine; accepted: {accepted}")
