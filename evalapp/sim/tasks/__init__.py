"""SkillForge tasks in the embedded world. Every module in this package is imported so that its
``@register`` tasks land in ``TASKS``; ``SIM_TASK_IDS`` are the 30 task ids this world is meant to run."""
from __future__ import annotations

import importlib
import pkgutil

from ...suggest import close_matches
from .base import (SIM_TASK_IDS, SPECS, TASKS, MobSpawn, Precondition, Scorer, Task, TaskSpec,  # noqa: F401
                   register)

for _m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")


def get_task(task_id: str) -> Task:
    """The registered task, or a ValueError with "did you mean" and what exists."""
    if task_id in TASKS:
        return TASKS[task_id]
    close = close_matches(task_id, list(TASKS) + list(SPECS), n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    if task_id in SPECS:
        raise ValueError(f"task {task_id!r} is a SkillForge task but is not implemented in the embedded world yet. "
                         f"Implemented: {', '.join(sorted(TASKS))}")
    raise ValueError(f"unknown task {task_id!r}.{hint} Implemented: {', '.join(sorted(TASKS))}")
