"""One evaluation path: train a reward on a seed and score it; one cache + journal + backend for all of it.

* :mod:`~revolverl.evaluation.records`: :class:`RunRecord` (one training, scored) and
  :class:`EvalResult` (one job, one journal line), :func:`read_journal`;
* :mod:`~revolverl.evaluation.scoring`: F_train, F_post, F_total; :func:`run_seed` and
  :func:`score_seed`, the one path for programs, original rewards and baselines;
* :mod:`~revolverl.evaluation.jobs`: single, population and single-seed jobs for the backends;
* :mod:`~revolverl.evaluation.evaluator`: the :class:`Evaluator` (cache, journal, backend, halving);
* :mod:`~revolverl.evaluation.seeds`: training seeds of searches, validations and comparisons, disjoint.
"""

from revolverl.evaluation.evaluator import Evaluator
from revolverl.evaluation.jobs import evaluate_batch, evaluate_expression, evaluate_run
from revolverl.evaluation.records import EvalResult, RunRecord, cache_key, read_journal
from revolverl.evaluation.scoring import FITNESS_MODES, combine, mean_over_seeds, run_seed, run_seed_until, score_seed
from revolverl.evaluation.seeds import comparison_seeds, post_seed, search_seeds, validation_seeds
from revolverl.evaluation.spec import FIDELITIES, EvalSpec, Fidelity

__all__ = [
    "FIDELITIES",
    "FITNESS_MODES",
    "EvalResult",
    "EvalSpec",
    "Evaluator",
    "Fidelity",
    "RunRecord",
    "cache_key",
    "combine",
    "comparison_seeds",
    "evaluate_batch",
    "evaluate_expression",
    "evaluate_run",
    "mean_over_seeds",
    "post_seed",
    "read_journal",
    "run_seed",
    "run_seed_until",
    "score_seed",
    "search_seeds",
    "validation_seeds",
]
