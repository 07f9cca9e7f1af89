"""SkillForge tasks in the embedded world. Every module in this package is imported so that its
``@register`` tasks land in ``TASKS``; ``SIM_TASK_IDS`` are the 30 task ids this world is meant to run."""
from __future__ import annotations

import importlib
import pkgutil

from ...suggest import did_you_mean
from .base import (SIM_TASK_IDS, SPECS, TASKS, MobSpawn, Precondition, Scorer, Task, TaskSpec,  # noqa: F401
                   register)

for _m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")


def get_task(task_id: str) -> Task:
    """The registered task, or a ValueError with "did you mean" and what exists."""
    if task_id in TASKS:
        return TASKS[task_id]
    if task_id in SPECS:
        raise ValueError(f"task {task_id!r} is a SkillForge task but is not implemented in the embedded world yet. "
                         f"Implemented: {', '.join(sorted(TASKS))}")
    hint = did_you_mean(task_id, list(TASKS) + list(SPECS))
    raise ValueError(f"unknown task {task_id!r}{hint} (implemented: {', '.join(sorted(TASKS))})")
