"""The paper's T-Maze experiments (Sec. 5.1, 5.2) as data, a resumable parallel ``reproduce``,
their results on disk, and the paper's final-performance statistics.

* :mod:`~memrl_core.experiments.specs`: :data:`EXPERIMENTS` (``passive-tmaze``,
  ``active-tmaze``, ``active-scaling``), each with ``quick`` and ``full`` budgets;
* :mod:`~memrl_core.experiments.runner`: :func:`reproduce`;
* :mod:`~memrl_core.experiments.results`: :func:`load_results`, :func:`final_performance`,
  :func:`final_table`, :func:`score`.
"""

from memrl_core.experiments.results import (
    ExperimentResults,
    RunResult,
    describe,
    final_performance,
    final_table,
    load_results,
    results_dir,
    score,
)
from memrl_core.experiments.runner import reproduce
from memrl_core.experiments.specs import (
    EXPERIMENTS,
    Arm,
    Budget,
    ExperimentSpec,
    RunSpec,
    get_experiment,
)

__all__ = [
    "EXPERIMENTS",
    "Arm",
    "Budget",
    "ExperimentResults",
    "ExperimentSpec",
    "RunResult",
    "RunSpec",
    "describe",
    "final_performance",
    "final_table",
    "get_experiment",
    "load_results",
    "reproduce",
    "results_dir",
    "score",
]

# --- Pixel tasks: Passive Visual Match and Key-to-Door with SAC-Discrete + CNN ----------------
# Their specs join EXPERIMENTS, so `reproduce` and the CLI run them like the T-Maze sweeps.
from memrl_core.experiments.pixel import (  # noqa: E402
    PIXEL_EXPERIMENTS,
    PixelBudget,
    PixelExperimentSpec,
    PixelRunSpec,
    get_pixel_experiment,
    scripted_references,
)

EXPERIMENTS.update(PIXEL_EXPERIMENTS)
__all__ += [
    "PIXEL_EXPERIMENTS",
    "PixelBudget",
    "PixelExperimentSpec",
    "PixelRunSpec",
    "get_pixel_experiment",
    "scripted_references",
]

# --- Occlusion tasks: -P / -V with context-64 TD3, LSTM vs GPT ------------------------------
# The spec joins EXPERIMENTS, so `reproduce occlusion` and the CLI run it like the others.
from memrl_core.experiments.occlusion import (  # noqa: E402
    OCCLUSION,
    OcclusionBudget,
    OcclusionResults,
    OcclusionRunSpec,
    OcclusionSpec,
    load_occlusion_results,
)

EXPERIMENTS[OCCLUSION.name] = OCCLUSION  # type: ignore[assignment]
__all__ += [
    "OCCLUSION",
    "OcclusionBudget",
    "OcclusionResults",
    "OcclusionRunSpec",
    "OcclusionSpec",
    "load_occlusion_results",
]
