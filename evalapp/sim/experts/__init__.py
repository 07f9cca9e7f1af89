"""Scripted experts, one per task (modules in this package register themselves)."""
from __future__ import annotations

import importlib
import pkgutil

from .base import EXPERTS, Expert, aimed_at, angles_to, look_at, register_expert, turn_towards, walk_to  # noqa: F401

for _m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")


def make_expert(task_id: str) -> Expert:
    if task_id not in EXPERTS:
        raise ValueError(f"no scripted expert for task {task_id!r}; experts exist for: {', '.join(sorted(EXPERTS))}")
    return EXPERTS[task_id]()
