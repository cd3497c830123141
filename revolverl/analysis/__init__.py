"""Evaluation of rewards as in the paper: TAC, permutation tests, learning-curve metrics, plots, summaries, tables.

Plain functions over arrays and files a run wrote; nothing here imports hydra or trains anything.
"""

from revolverl.analysis.comparison_figure import ComparisonRow, comparison_row, episode_values, plot_comparison
from revolverl.analysis.comparison_tables import TABLE2_ENVS, TABLE2_METHODS, markdown, table2, table2_column
from revolverl.analysis.curves import (
    CurveBand,
    align_curves,
    curve_band,
    final_performance,
    frames_to_threshold,
    moving_average,
    stability,
)
from revolverl.analysis.gp_plots import plot_generations, plot_tree_sizes
from revolverl.analysis.plots import plot_curve_panels, plot_learning_curves, plot_tac, plot_violins
from revolverl.analysis.stats import (
    ConfidenceInterval,
    PermutationResult,
    bootstrap_ci,
    mean_ci,
    paired_permutation_test,
    permutation_test,
    seed_permutation_test,
    seeds_won,
)
from revolverl.analysis.summary import episodic_stability, reward_label, summarize, training_curve
from revolverl.analysis.tac import TAC_METHODS, tac, tac_by_reward

__all__ = [
    "TABLE2_ENVS",
    "TABLE2_METHODS",
    "TAC_METHODS",
    "ComparisonRow",
    "ConfidenceInterval",
    "CurveBand",
    "PermutationResult",
    "align_curves",
    "bootstrap_ci",
    "comparison_row",
    "curve_band",
    "episode_values",
    "episodic_stability",
    "final_performance",
    "frames_to_threshold",
    "markdown",
    "mean_ci",
    "moving_average",
    "paired_permutation_test",
    "permutation_test",
    "plot_comparison",
    "plot_curve_panels",
    "plot_generations",
    "plot_learning_curves",
    "plot_tac",
    "plot_tree_sizes",
    "plot_violins",
    "reward_label",
    "seed_permutation_test",
    "seeds_won",
    "stability",
    "summarize",
    "table2",
    "table2_column",
    "tac",
    "tac_by_reward",
    "training_curve",
]
