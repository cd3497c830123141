"""RevolveRL: end-goal-driven reward discovery by genetic programming.

The Python API: :func:`evolve` (the GP search), :func:`train` (one reward, one seed) and
:func:`compare` (rewards on the same seeds, the paper's statistics). Each takes the config of
its recipe (a nested dict shaped as ``conf/``, or its typed schema from :mod:`revolverl.api`)
and returns a typed result; the recipes are these calls under ``@hydra.main``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from revolverl.runtime.workers import die_with_parent as _die_with_parent

_die_with_parent()  # first: a worker of a dead parent stops before importing anything more

__version__ = "0.1.0"

if TYPE_CHECKING:
    from revolverl.api import CompareConfig, CompareResult, EvolveConfig, EvolveResult, TrainConfig, TrainOutcome

__all__ = ["__version__", "compare", "evolve", "train"]


def evolve(
    config: EvolveConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> EvolveResult:
    """Evolve reward programs for a task by GP, scored by the end goal; write the run to ``out``.

    Args:
        config: ``recipes/evolve.py``'s config: :class:`~revolverl.api.EvolveConfig`, or plain data
            of its shape (``{"env": {"name": "taxi"}, "gp": {"pop": 8}, ...}``); missing keys take
            the schemas' defaults (the paper's where it gives them).
        out: the run directory (``evaluations.jsonl``, ``checkpoint.json``, ``logbook.csv``,
            ``best_reward.json``, ...); with ``resume`` in the config, that run is continued instead.
        progress: show a progress bar.

    Returns:
        The best program, its fitness, the logbook and every program's result.

    Raises:
        ValueError: a bad config (one message naming the key), or a run directory another
            process is writing (:class:`~revolverl.runtime.RunDirBusy`).

    Examples:
        >>> import revolverl, tempfile
        >>> result = revolverl.evolve({
        ...     "env": {"name": "mock"}, "gp": {"pop": 4, "generations": 1}, "fitness": {"seeds": 1},
        ...     "algo": {"frames": 512, "frames_per_batch": 512, "num_envs": 4, "minibatch_size": 256},
        ...     "evaluator": {"backend": "serial"}, "logger": {"mode": "disabled"}},
        ...     out=tempfile.mkdtemp(), progress=False)
        >>> result.generations, len(result.logbook)
        (1, 2)
    """
    from revolverl.api import evolve as _evolve

    return _evolve(config, out, progress)


def train(
    config: TrainConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> TrainOutcome:
    """Train a policy on one task with one reward and one seed, and score it by the end goal.

    Args:
        config: ``recipes/train.py``'s config (:class:`~revolverl.api.TrainConfig` or its plain data).
        out: where ``metrics.json``, ``learning_curve.csv`` and ``policy.pt`` go (None: nowhere).
        progress: show a progress bar.

    Returns:
        The run's record (F_train, F_post, F_total, ...) and the trained model.

    Examples:
        >>> import revolverl
        >>> outcome = revolverl.train({"env": {"name": "mock"}, "reward": "expr:x_velocity",
        ...     "algo": {"frames": 512, "frames_per_batch": 256, "num_envs": 4, "minibatch_size": 128,
        ...              "eval_episodes": 2}}, progress=False)
        >>> outcome.record.frames, outcome.record.post_episodes
        (512, 2)
    """
    from revolverl.api import train as _train

    return _train(config, out, progress)


def compare(
    config: CompareConfig | Mapping[str, Any] | None = None, out: str | Path | None = None, progress: bool = True
) -> CompareResult:
    """Train several rewards on the same seeds, then the paper's statistics, tables and plots, in ``out``.

    The seeds are :func:`~revolverl.evaluation.comparison_seeds`: never those an evolve run
    selected its programs on. A run killed and resumed (``resume`` in the config) retrains
    nothing its journal (``runs.jsonl``) holds.

    Args:
        config: ``recipes/compare.py``'s config (:class:`~revolverl.api.CompareConfig` or its plain data).
        out: the run directory (ignored with ``resume``).
        progress: show a progress bar.

    Returns:
        The per-reward summary and every training's record.

    Examples:
        >>> import revolverl, tempfile
        >>> result = revolverl.compare({"env": {"name": "mock"}, "rewards": ["original", "expr:x_velocity"],
        ...     "seeds": 1, "eval_episodes": 2, "permutations": 10, "evaluator": {"backend": "serial"},
        ...     "logger": {"mode": "disabled"},
        ...     "algo": {"frames": 512, "frames_per_batch": 256, "num_envs": 4, "minibatch_size": 128}},
        ...     out=tempfile.mkdtemp(), progress=False)
        >>> result.seeds, sorted(result.summary)
        ([500], ['expr:x_velocity', 'original'])
    """
    from revolverl.api import compare as _compare

    return _compare(config, out, progress)
