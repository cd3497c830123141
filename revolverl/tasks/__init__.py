"""Task registry: every environment of the paper, CartPole, and a mock env.

>>> from revolverl import tasks
>>> tasks.names()[:3]
['ant', 'bipedal_walker', 'blackjack']
>>> tasks.get("taxi").features["taxi_row"]
<class 'float'>
"""

from revolverl.tasks import box2d, classic, mock, mujoco, toy_text  # noqa: F401  (registration)
from revolverl.tasks.base import Metric, StepBatch, Task, get, names, register

__all__ = ["Metric", "StepBatch", "Task", "get", "names", "register"]
