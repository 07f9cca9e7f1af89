"""Studies: which agents and tasks compete, under which protocol and pair scheduler.

A researcher creates one study per question ("GROOT vs STEVE-1 on the build group, active scheduling"),
closes the ones that are done, and annotators judge the first open study (or the one their link names:
``/judge?study=NAME``). Every field is checked against the database before anything is written, so
a typo in an agent, task or scheduler name is an error with a suggestion, never a study that silently
serves nothing.
"""
from __future__ import annotations

from typing import Any, Optional

from .. import errors
from ..names import check_name, decimal_number
from ..store import studies as rows
from ..store.db import Database
from ..store.studies import StudyRow
from ..suggest import close_matches
from .crowd_settings import CROWD_DEFAULTS, CROWD_FIELDS, CrowdSettingError, check_crowd_fields, crowd_dict
from ..store import judging as judging_sql
from .candidates import serving_report
from .lengths import DEFAULT_RULE, LengthRuleError, describe_rules, parse_length_rules
from .schedulers import scheduler_names

__all__ = ["FIELDS", "StudyError", "StudyExists", "NoStudy", "StudyClosed", "study_dict", "create_study", "update_study",
           "get_study", "list_studies", "serving_status"]

# the fields a study may be created or updated with (anything else is a programming error)
FIELDS = ("agents", "tasks", "scheduler", "allow_ties", "ask_levels", "repeat_fraction", "gold_fraction",
          "active", "length_rules") + CROWD_FIELDS
DEFAULTS = {"agents": None, "tasks": None, "allow_ties": False, "ask_levels": False, "scheduler": "uniform",
            "repeat_fraction": 0.0, "gold_fraction": 0.0, "active": True, "length_rules": None, **CROWD_DEFAULTS}


class StudyError(errors.InvalidInput):
    """A study field that cannot be stored (the message names the field and says what is accepted)."""


class StudyExists(StudyError, errors.Conflict):
    status = 409


class NoStudy(errors.NotFound):
    """No study of that name, or none open at all (404)."""


class StudyClosed(NoStudy):
    """The study was closed (or a crowd study made private): nothing more is served or accepted in it (410)."""

    status = 410


def _hint(word: str, options: Any) -> str:
    """`` Did you mean 'x'?`` (a sentence of its own after the message's full stop), or ``""``."""
    close = close_matches(word, options, n=1, cutoff=0.6)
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


def _check_agents(db: Database, names: Optional[list[str]]) -> Optional[list[str]]:
    if names is None:
        return None
    known = rows.agent_name_set(db)
    for n in names:
        if n not in known:
            raise StudyError(f"agents: there is no agent called {n!r}.{_hint(n, known)}")
    if len(names) < 2:
        raise StudyError("agents: a study compares at least 2 agents")
    return names


def _check_tasks(db: Database, names: Optional[list[str]]) -> Optional[list[str]]:
    """Task ids; ``group:NAME`` expands to every task of that group (e.g. ``group:build``)."""
    if names is None:
        return None
    tasks = rows.task_ids_and_groups(db)
    ids = [t for t, _ in tasks]
    groups = sorted({g for _, g in tasks})
    out: list[str] = []
    for n in names:
        if n.startswith("group:"):
            g = n[len("group:"):]
            if g not in groups:
                raise StudyError(f"tasks: there is no task group {g!r} (groups: {', '.join(groups)})."
                                 f"{_hint(g, groups)}")
            out += [t for t, tg in tasks if tg == g and t not in out]
        elif n in ids:
            if n not in out:
                out.append(n)
        else:
            raise StudyError(f"tasks: there is no task {n!r}.{_hint(n, ids)}")
    return out


def _fraction(name: str, value: Any) -> float:
    return decimal_number(value, name, 0.0, 1.0, error=StudyError)


def _checked(db: Database, current: dict[str, Any], fields: dict[str, Any]) -> dict[str, Any]:
    """The columns to write: ``fields`` checked, on top of the study's ``current`` values."""
    unknown = set(fields) - set(FIELDS)
    if unknown:
        raise TypeError(f"unknown study fields: {', '.join(sorted(unknown))}")
    out: dict[str, Any] = {}
    if "agents" in fields:
        out["agents"] = _check_agents(db, _names(fields["agents"], "agents"))
    if "tasks" in fields:
        out["tasks"] = _check_tasks(db, _names(fields["tasks"], "tasks"))
    if "scheduler" in fields:
        name = str(fields["scheduler"] or "").strip()
        known = scheduler_names()
        if name not in known:
            raise StudyError(f"scheduler: {name!r} is not a scheduler (one of {', '.join(known)})."
                             f"{_hint(name, known)}")
        out["scheduler"] = name
    if "length_rules" in fields:
        try:
            out["length_rules"] = parse_length_rules(fields["length_rules"],
                                                     [t for t, _ in rows.task_ids_and_groups(db)])
        except LengthRuleError as e:
            raise StudyError(str(e)) from None
    for flag in ("allow_ties", "ask_levels", "active"):
        if flag in fields:
            out[flag] = bool(fields[flag])
    for key in ("repeat_fraction", "gold_fraction"):
        if key in fields:
            out[key] = _fraction(key, fields[key])
    total = (out.get("repeat_fraction", current["repeat_fraction"]) or 0.0) + \
        (out.get("gold_fraction", current["gold_fraction"]) or 0.0)
    if total > 1.0:
        raise StudyError(f"repeat_fraction + gold_fraction must be at most 1, got {total:g}")
    try:
        out.update(check_crowd_fields(current, {k: v for k, v in fields.items() if k in CROWD_FIELDS}))
    except CrowdSettingError as e:
        raise StudyError(str(e)) from None
    return out


def study_dict(st: StudyRow) -> dict[str, Any]:
    return {"id": st.id, "name": st.name, "agents": st.agents, "tasks": st.tasks, "scheduler": st.scheduler,
            "allow_ties": st.allow_ties, "ask_levels": st.ask_levels, "repeat_fraction": st.repeat_fraction,
            "gold_fraction": st.gold_fraction or 0.0, "active": st.active,
            "length_rules": dict(st.length_rules or {"*": DEFAULT_RULE}), "length": describe_rules(st.length_rules),
            "created_at": st.created_at.isoformat() if st.created_at else None, **crowd_dict(st)}


def _valid_name(name: Any) -> str:
    name = (name or "").strip() if isinstance(name, str) else ""
    if not name:
        raise StudyError("name: a study needs a name")
    if len(name) > 120:
        raise StudyError("name: at most 120 characters")
    return check_name("study", name, StudyError)


def create_study(db: Database, name: str, **fields: Any) -> dict[str, Any]:
    """A new study (all agents and all tasks unless named; the paper's protocol unless set): its dict.

    fields: agents, tasks (ids or ``group:G``), scheduler, allow_ties, ask_levels, repeat_fraction,
    gold_fraction, active. Raises StudyExists / StudyError (nothing is written then)."""
    name = _valid_name(name)
    exists = StudyExists(f"name: there is already a study called {name!r}")
    if rows.find_study(db, name) is not None:
        raise exists
    values = {**DEFAULTS, **_checked(db, DEFAULTS, fields), "name": name}
    st = rows.insert_study(db, values)
    if st is None:
        raise exists
    return study_dict(st)


def _find(db: Database, name: str) -> StudyRow:
    st = rows.find_study(db, name)
    if st is None:
        raise NoStudy(f"there is no study called {name!r}.{_hint(name, rows.study_names(db))}")
    return st


def update_study(db: Database, name: str, **fields: Any) -> dict[str, Any]:
    """Change the given fields of study ``name`` (:class:`NoStudy` if there is none); its dict afterwards.

    Judgments already made stay in the study. New pairs follow the new agents, tasks and scheduler
    from the next request on (the pair caches are keyed by the study's agents and tasks)."""
    st = _find(db, name)
    return study_dict(rows.save_study(db, name, _checked(db, st._asdict(), fields)))


def get_study(db: Database, name: str) -> dict[str, Any]:
    return study_dict(_find(db, name))


def list_studies(db: Database, serving: bool = False) -> list[dict[str, Any]]:
    """Every study as :func:`study_dict`, oldest first; with ``serving``, each with what it can serve and why not
    (:func:`evalapp.arena.candidates.serving_report`) under ``"serving"``."""
    out = []
    for st in rows.all_studies(db):
        d = study_dict(st)
        if serving:
            d["serving"] = serving_status(db, st)
        out.append(d)
    return out


def serving_status(db: Database, study: str | StudyRow) -> dict[str, Any]:
    """What the study can serve and why not where it cannot (see :func:`~evalapp.arena.candidates.serving_report`)."""
    st = _find(db, study) if isinstance(study, str) else study
    with judging_sql.reader(db) as conn:
        return serving_report(conn, st)
