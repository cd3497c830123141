"""Task registry: every environment of the paper, CartPole, a mock env, and the user's own.

A user's env joins by a YAML file (:mod:`revolverl.tasks.custom`: ``env.task`` in ``conf/env/<name>.yaml``),
by :func:`register` (a :class:`Task`), or by an entry point of the :data:`ENTRY_POINTS` group.

Examples:
    >>> from revolverl import tasks
    >>> tasks.names()[:3]
    ['ant', 'bipedal_walker', 'blackjack']
    >>> tasks.get("taxi").features["taxi_row"]
    <class 'float'>
"""

from revolverl.tasks import box2d, classic, mock, mujoco, toy_text  # noqa: F401  (registration)
from revolverl.tasks.base import ENTRY_POINTS, Metric, StepBatch, Task, get, names, register, unregister
from revolverl.tasks.custom import ConfigTask, TaskSpec, from_spec, load

__all__ = ["ENTRY_POINTS", "ConfigTask", "Metric", "StepBatch", "Task", "TaskSpec", "from_spec", "get", "load",
           "names", "register", "unregister"]  # fmt: skip
