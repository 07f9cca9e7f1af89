"""The one registry of pair schedulers: every name a study may give, and the scheduler that serves it.

``uniform`` is the paper's rule (:func:`evalapp.arena.pairs.uniform_scheduler`). ``balanced`` and ``active`` are
the rating rules of those names in ``evalapp.ratings.scheduling`` (agent level, pure arrays: what
``evalapp simulate`` runs), served over videos by :class:`evalapp.arena.adaptive.RatingsScheduler`; they are built
on first use, because they load NumPy, SciPy and Numba, which saving or listing a study does not need.
:func:`register_scheduler` adds one (a plug-in, a test). An unknown name is an :class:`UnknownScheduler` that says
what exists (a study's scheduler is checked when the study is saved, so serving never meets one).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Optional, Union

from ..errors import NotFound
from ..suggest import did_you_mean
from .pairs import Scheduler, uniform_scheduler

__all__ = ["UnknownScheduler", "RatingRule", "SCHEDULERS", "register_scheduler", "get_scheduler", "scheduler_names"]


class UnknownScheduler(NotFound):
    """No scheduler has this name; the message lists those that do."""


@dataclass(frozen=True)
class RatingRule:
    """A registry entry built on first use: the rating rule ``name`` of ``evalapp.ratings.scheduling``."""

    name: str

    def build(self) -> Scheduler:
        from ..ratings.scheduling import get_rule
        from .adaptive import RatingsScheduler

        return RatingsScheduler(self.name, get_rule(self.name))


SCHEDULERS: dict[str, Union[Scheduler, RatingRule]] = {
    "uniform": uniform_scheduler,
    "balanced": RatingRule("balanced"),
    "active": RatingRule("active"),
}
_lock = threading.Lock()


def register_scheduler(name: str, scheduler: Scheduler) -> None:
    """Make ``scheduler`` available to studies whose ``scheduler`` is ``name``."""
    with _lock:
        SCHEDULERS[name] = scheduler


def scheduler_names() -> list[str]:
    """Every name a study may give, sorted."""
    return sorted(SCHEDULERS)


def get_scheduler(name: Optional[str]) -> Scheduler:
    """The scheduler called ``name`` (None: ``uniform``); :class:`UnknownScheduler` for a name none has."""
    name = name or "uniform"
    found = SCHEDULERS.get(name)
    if found is None:
        known = scheduler_names()
        raise UnknownScheduler(f"{name!r} is not a scheduler (one of {', '.join(known)}){did_you_mean(name, known)}")
    if isinstance(found, RatingRule):
        with _lock:
            found = SCHEDULERS[name]
            if isinstance(found, RatingRule):
                found = SCHEDULERS[name] = found.build()
    return found
