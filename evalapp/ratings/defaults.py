"""The ratings' defaults and choices that the command line shows, in a module without NumPy: `evalapp ratings
--help` and `evalapp simulate --help` print them without loading the rating code (tests check that they match the
registries they name)."""
from __future__ import annotations

__all__ = ["ELO_ORDERS", "TIES_MODELS", "SCHEDULER_NAMES"]

ELO_ORDERS = 100  # random orders for the Elo over orders (at least 100: the median and 95% range need them)
TIES_MODELS = ("half", "davidson")  # how the BT column counts a tie (bradley_terry.bt_with_intervals)
SCHEDULER_NAMES = ("active", "balanced", "uniform")  # the keys of scheduling.RULES, sorted
