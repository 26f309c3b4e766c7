"""The one switch between a quick budget (CI, live widgets, a laptop) and the full budget.

Notebooks and experiment specs read ``MEMRL_BUDGET`` (``quick`` by default, or ``full``) so that
CI, a student and the committed results all run the same code at different sizes.
"""

import os

BUDGETS = ("quick", "full")


def current_budget() -> str:
    """The budget named by the ``MEMRL_BUDGET`` environment variable (default ``"quick"``)."""
    budget = os.environ.get("MEMRL_BUDGET", "quick")
    if budget not in BUDGETS:
        raise ValueError(f"MEMRL_BUDGET must be one of {BUDGETS}, got {budget!r}")
    return budget
