"""What runs around the library: registries, backends, journals, tracking, atomic writes, run locks.

Nothing here knows about rewards or learners; :mod:`revolverl.evaluation` and the API build on it.
"""

from revolverl.runtime.backends import BACKENDS, Backend, JobFailed
from revolverl.runtime.files import atomic_write_text, write_csv, write_json
from revolverl.runtime.journal import append_jsonl, read_jsonl
from revolverl.runtime.lock import RunDirBusy, RunLock
from revolverl.runtime.registry import Registry
from revolverl.runtime.tracking import Tracker

__all__ = [
    "BACKENDS",
    "Backend",
    "JobFailed",
    "Registry",
    "RunDirBusy",
    "RunLock",
    "Tracker",
    "append_jsonl",
    "atomic_write_text",
    "read_jsonl",
    "write_csv",
    "write_json",
]
