"""Append-only JSON-lines journals that survive a killed writer.

A record is appended as one line and fsynced, so a crash loses at most the line
being written. When a journal is read back, a truncated last line (the write a
SIGKILL interrupted) is detected and cut off the file, so that the next append
starts on a line of its own; corruption anywhere else is an error. A ``.gz`` journal (a
finished one, compressed for the results book) is read as it is, never repaired.
"""

from __future__ import annotations

import gzip
import json
import os
import warnings
from pathlib import Path
from typing import Any

from revolverl.runtime.files import atomic_write_text


def append_jsonl(path: str | os.PathLike, record: dict[str, Any] | str) -> None:
    """Append ``record`` (a dict, or a JSON string) as one line and flush it to disk."""
    line = record if isinstance(record, str) else json.dumps(record, default=float)
    with Path(path).open("a", encoding="utf-8") as fh:
        fh.write(line + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def read_jsonl(path: str | os.PathLike, repair: bool = True) -> list[dict[str, Any]]:
    """The records of a journal (none if it does not exist).

    Args:
        path: the journal.
        repair: cut a truncated last line off the file (with a warning).

    Raises:
        ValueError: a line other than the last is not valid JSON (named by its number).
    """
    path = Path(path)
    if not path.exists():
        return []
    if path.suffix == ".gz":
        text, repair = gzip.decompress(path.read_bytes()).decode("utf-8", errors="replace"), False
    else:
        text = path.read_text(encoding="utf-8", errors="replace")
    lines = text.split("\n")
    tail = lines.pop()  # "" when the file ends with a newline, as every complete append does
    out = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as err:
            raise ValueError(f"journal {str(path)!r} line {i + 1} is corrupt: {err}") from None
    if tail:
        try:
            out.append(json.loads(tail))  # complete, only its newline was lost
            keep = text + "\n"
        except json.JSONDecodeError:
            keep = text[: len(text) - len(tail)]
            warnings.warn(f"{path}: dropped a truncated last line ({len(tail)} characters, an interrupted write)",
                          stacklevel=2)  # fmt: skip
        if repair:
            atomic_write_text(path, keep)
    return out
