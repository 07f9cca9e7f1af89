"""Studies: which agents and tasks compete, under which protocol and pair scheduler.

A researcher creates one study per question ("GROOT vs STEVE-1 on the build group, active scheduling"),
closes the ones that are done, and annotators judge the first open study (or the one their link names:
``/judge?study=NAME``). Every field is validated against the database before anything is written, so
a typo in an agent, task or scheduler name is an error with a suggestion, never a study that silently
serves nothing.
"""
from __future__ import annotations

import difflib
import math
from typing import Any, Iterable, Optional

from sqlalchemy import select

from .db import Database
from .models import Agent, Study, Task

__all__ = ["StudyError", "StudyExists", "scheduler_names", "study_dict", "create_study", "update_study",
           "get_study"]

# the fields a study may be created or updated with (anything else is a programming error)
FIELDS = ("agents", "tasks", "scheduler", "allow_ties", "ask_levels", "repeat_fraction", "gold_fraction", "active")


class StudyError(ValueError):
    """A study field that cannot be stored (the message names the field and says what is accepted)."""


class StudyExists(StudyError):
    pass


def scheduler_names() -> list[str]:
    """The schedulers a study can name: the built-in ones, registered ones, and evalapp.ratings'."""
    from .judging import SCHEDULERS
    names = set(SCHEDULERS)
    try:
        from ..ratings.scheduling import SCHEDULERS as RATING_SCHEDULERS
        names |= set(RATING_SCHEDULERS)
    except ImportError:
        pass
    return sorted(names)


def _did_you_mean(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" Did you mean {close[0]!r}?" if close else ""


def _names(value: Any, what: str) -> Optional[list[str]]:
    """None (= all) or a list of distinct non-empty names, from a list or a comma-separated string."""
    if value is None:
        return None
    if isinstance(value, str):
        value = [v for v in (p.strip() for p in value.split(",")) if v]
        if not value:
            return None
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) and v.strip() for v in value):
        raise StudyError(f"{what} must be a list of names (or empty for all)")
    out: list[str] = []
    for v in value:
        v = v.strip()
        if v not in out:
            out.append(v)
    return out


def _check_agents(s, names: Optional[list[str]]) -> Optional[list[str]]:
    if names is None:
        return None
    known = set(s.scalars(select(Agent.name)))
    for n in names:
        if n not in known:
            raise StudyError(f"agents: there is no agent called {n!r}.{_did_you_mean(n, known)}")
    if len(names) < 2:
        raise StudyError("agents: a study compares at least 2 agents")
    return names


def _check_tasks(s, names: Optional[list[str]]) -> Optional[list[str]]:
    """Task ids; ``group:NAME`` expands to every task of that group (e.g. ``group:build``)."""
    if names is None:
        return None
    rows = s.execute(select(Task.id, Task.group).order_by(Task.id)).all()
    ids = [r.id for r in rows]
    groups = sorted({r.group for r in rows})
    out: list[str] = []
    for n in names:
        if n.startswith("group:"):
            g = n[len("group:"):]
            if g not in groups:
                raise StudyError(f"tasks: there is no task group {g!r} (groups: {', '.join(groups)})."
                                 f"{_did_you_mean(g, groups)}")
            out += [r.id for r in rows if r.group == g and r.id not in out]
        elif n in ids:
            if n not in out:
                out.append(n)
        else:
            raise StudyError(f"tasks: there is no task {n!r}.{_did_you_mean(n, ids)}")
    return out


def _fraction(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise StudyError(f"{name} must be a number between 0 and 1, got {str(value)[:40]!r}") from None
    if math.isnan(v) or not 0.0 <= v <= 1.0:
        raise StudyError(f"{name} must be between 0 and 1, got {v:g}")
    return v


def _apply(s, st: Study, fields: dict[str, Any]) -> None:
    unknown = set(fields) - set(FIELDS)
    if unknown:
        raise TypeError(f"unknown study fields: {', '.join(sorted(unknown))}")
    if "agents" in fields:
        st.agents = _check_agents(s, _names(fields["agents"], "agents"))
    if "tasks" in fields:
        st.tasks = _check_tasks(s, _names(fields["tasks"], "tasks"))
    if "scheduler" in fields:
        name = str(fields["scheduler"] or "").strip()
        known = scheduler_names()
        if name not in known:
            raise StudyError(f"scheduler: {name!r} is not a scheduler (one of {', '.join(known)})."
                             f"{_did_you_mean(name, known)}")
        st.scheduler = name
    for flag in ("allow_ties", "ask_levels", "active"):
        if flag in fields:
            setattr(st, flag, bool(fields[flag]))
    for key in ("repeat_fraction", "gold_fraction"):
        if key in fields:
            setattr(st, key, _fraction(key, fields[key]))
    if (st.repeat_fraction or 0.0) + (st.gold_fraction or 0.0) > 1.0:
        raise StudyError(f"repeat_fraction + gold_fraction must be at most 1, got "
                         f"{(st.repeat_fraction or 0.0) + (st.gold_fraction or 0.0):g}")


def study_dict(st: Study) -> dict[str, Any]:
    return {"id": st.id, "name": st.name, "agents": st.agents, "tasks": st.tasks, "scheduler": st.scheduler,
            "allow_ties": st.allow_ties, "ask_levels": st.ask_levels, "repeat_fraction": st.repeat_fraction,
            "gold_fraction": st.gold_fraction or 0.0, "active": st.active,
            "created_at": st.created_at.isoformat() if st.created_at else None}


def _valid_name(name: Any) -> str:
    name = (name or "").strip() if isinstance(name, str) else ""
    if not name:
        raise StudyError("name: a study needs a name")
    if len(name) > 120:
        raise StudyError("name: at most 120 characters")
    return name


def create_study(db: Database, name: str, **fields: Any) -> dict[str, Any]:
    """A new study (all agents and all tasks unless named; the paper's protocol unless set): its dict.

    fields: agents, tasks (ids or ``group:G``), scheduler, allow_ties, ask_levels, repeat_fraction,
    gold_fraction, active. Raises StudyExists / StudyError (nothing is written then)."""
    name = _valid_name(name)
    with db.write() as s:
        if s.scalar(select(Study.id).where(Study.name == name)) is not None:
            raise StudyExists(f"name: there is already a study called {name!r}")
        st = Study(name=name, agents=None, tasks=None, allow_ties=False, ask_levels=False, scheduler="uniform",
                   repeat_fraction=0.0, gold_fraction=0.0, active=True)
        _apply(s, st, fields)
        s.add(st)
        s.flush()
        return study_dict(st)


def _find(s, name: str) -> Study:
    st = s.scalar(select(Study).where(Study.name == name))
    if st is None:
        names = list(s.scalars(select(Study.name)))
        raise LookupError(f"there is no study called {name!r}.{_did_you_mean(name, names)}")
    return st


def update_study(db: Database, name: str, **fields: Any) -> dict[str, Any]:
    """Change the given fields of study ``name`` (LookupError if there is none); its dict afterwards.

    Judgments already made stay in the study. New pairs follow the new agents, tasks and scheduler
    from the next request on (the pair caches are keyed by the study's agents and tasks)."""
    with db.write() as s:
        st = _find(s, name)
        _apply(s, st, fields)
        return study_dict(st)


def get_study(db: Database, name: str) -> dict[str, Any]:
    with db.session() as s:
        return study_dict(_find(s, name))
