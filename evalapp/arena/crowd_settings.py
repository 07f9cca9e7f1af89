"""The crowd settings of a study, checked: its public link, the platform's id parameters, what a participant owes
(quota, daily cap, completion code or URL), how a vote is earned (the minimum watch rule) and the optional questions.

Why the parameter names are settings: Prolific sends ``PROLIFIC_PID``, ``STUDY_ID`` and ``SESSION_ID``; MTurk-style
platforms send others (``workerId``, ``assignmentId``...). An empty study or session parameter is not asked for.
"""
from __future__ import annotations

import math
import re
from typing import Any, Optional
from urllib.parse import urlsplit

from .. import errors
from ..names import name_problem, whole_number

__all__ = ["CROWD_FIELDS", "CROWD_DEFAULTS", "PROLIFIC_PARAMS", "check_crowd_fields", "min_watch_text",
           "crowd_dict"]

PROLIFIC_PARAMS = ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID"]
CROWD_FIELDS = ("public", "participant_params", "quota", "daily_cap", "min_watch", "completion_code",
                "completion_url", "instructions", "require_desktop", "allow_both_bad", "criteria", "ask_reason",
                "places", "return_url")
CROWD_DEFAULTS: dict[str, Any] = {
    "public": False, "participant_params": None, "quota": None, "daily_cap": None, "min_watch_s": None,
    "min_watch_share": None, "completion_code": "", "completion_url": "", "instructions": "",
    "require_desktop": False, "allow_both_bad": False, "criteria": None, "ask_reason": False, "places": None,
    "return_url": ""}
_PARAM = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]{0,39}")
_SECONDS = re.compile(r"[0-9]{1,5}(\.[0-9]{1,3})?")
_PERCENT = re.compile(r"([0-9]{1,3}(\.[0-9]{1,2})?)%")
MAX_COUNT = 100_000
MAX_INSTRUCTIONS = 20_000
MAX_CRITERIA = 10


class CrowdSettingError(errors.InvalidInput):
    """A crowd setting that cannot be stored; the message names the field and what it accepts."""


def _params(value: Any) -> Optional[list[str]]:
    if value is None:
        return None
    parts = value.split(",") if isinstance(value, str) else value
    if not isinstance(parts, (list, tuple)) or not all(isinstance(p, str) for p in parts) or len(parts) > 3:
        raise CrowdSettingError("participant_params: up to 3 query parameter names, participant,study,session "
                                f"(e.g. {','.join(PROLIFIC_PARAMS)})")
    names = [p.strip() for p in parts] + [""] * (3 - len(parts))
    if not names[0]:
        raise CrowdSettingError("participant_params: the first name (the participant id's parameter) is required")
    for n in names:
        if n and not _PARAM.fullmatch(n):
            raise CrowdSettingError(f"participant_params: {n[:40]!r} is not a query parameter name (letters, digits, "
                                    "_ . -, at most 40)")
    if len({n for n in names if n}) != len([n for n in names if n]):
        raise CrowdSettingError("participant_params: the three names must differ")
    return names


def _count(name: str, value: Any) -> Optional[int]:
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    return whole_number(value, name, lo=1, hi=MAX_COUNT, error=CrowdSettingError)


def _min_watch(value: Any) -> tuple[Optional[float], Optional[float]]:
    """``"30"`` -> 30 s since served; ``"80%"`` -> both videos played to 80% of their length; empty -> no rule."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None, None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = f"{value:g}"
    text = str(value).strip()
    m = _PERCENT.fullmatch(text)
    if m:
        share = float(m.group(1)) / 100
        if not 0 < share <= 1:
            raise CrowdSettingError(f"min_watch: a share must be above 0% and at most 100%, got {text}")
        return None, share
    if _SECONDS.fullmatch(text) and 0 < float(text) <= 3600:
        return float(text), None
    raise CrowdSettingError(f"min_watch must be SECONDS (e.g. 30, at most 3600) or PERCENT% (e.g. 80%), "
                            f"got {text[:40]!r}")


def _text(name: str, value: Any, limit: int, one_line: bool = True) -> str:
    text = "" if value is None else value
    if not isinstance(text, str):
        raise CrowdSettingError(f"{name} must be text")
    text = text.strip().replace("\r\n", "\n")
    if len(text) > limit:
        raise CrowdSettingError(f"{name}: at most {limit} characters, got {len(text)}")
    for line in text.split("\n") if not one_line else [text]:
        # the name rule's character checks (controls, bidirectional overrides); slashes are fine in text
        problem = name_problem("x" + line.replace("/", "x").replace("\\", "x").replace("\t", " "))
        if problem:
            raise CrowdSettingError(f"{name}: {problem}")
    return text


def _url(value: Any, name: str = "completion_url") -> str:
    url = _text(name, value, 1000)
    if not url:
        return ""
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.netloc or any(c.isspace() for c in url):
        raise CrowdSettingError(f"{name} must be an http(s) address, got {url[:60]!r}")
    return url


def _criteria(value: Any) -> Optional[list[str]]:
    if value is None:
        return None
    items = re.split(r"[\n,]", value) if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(c, str) for c in items):
        raise CrowdSettingError("criteria must be a list of questions (or a comma- or line-separated text)")
    out: list[str] = []
    for c in items:
        c = _text("criteria", c, 200)
        if c and c not in out:
            out.append(c)
    if len(out) > MAX_CRITERIA:
        raise CrowdSettingError(f"criteria: at most {MAX_CRITERIA} questions, got {len(out)}")
    return out or None


def check_crowd_fields(current: dict[str, Any], fields: dict[str, Any]) -> dict[str, Any]:
    """The crowd columns to write for ``fields`` (a subset of :data:`CROWD_FIELDS`), on top of ``current``."""
    out: dict[str, Any] = {}
    for flag in ("public", "require_desktop", "allow_both_bad", "ask_reason"):
        if flag in fields:
            out[flag] = bool(fields[flag])
    if "participant_params" in fields:
        out["participant_params"] = _params(fields["participant_params"])
    for key in ("quota", "daily_cap", "places"):
        if key in fields:
            out[key] = _count(key, fields[key])
    if "min_watch" in fields:
        out["min_watch_s"], out["min_watch_share"] = _min_watch(fields["min_watch"])
    if "completion_code" in fields:
        out["completion_code"] = _text("completion_code", fields["completion_code"], 200)
    if "completion_url" in fields:
        out["completion_url"] = _url(fields["completion_url"])
    if "return_url" in fields:
        out["return_url"] = _url(fields["return_url"], "return_url")
    if "instructions" in fields:
        out["instructions"] = _text("instructions", fields["instructions"], MAX_INSTRUCTIONS, one_line=False)
    if "criteria" in fields:
        out["criteria"] = _criteria(fields["criteria"])
    merged = {**current, **out}
    if merged.get("public") and not merged.get("quota"):
        raise CrowdSettingError("a public study needs a quota: --quota N judgments per participant")
    return out


def min_watch_text(seconds: Optional[float], share: Optional[float]) -> str:
    """The rule as it is set: ``"30s"``, ``"80%"`` or ``""``."""
    if seconds:
        return f"{seconds:g}s"
    if share:
        return f"{share * 100:g}%"
    return ""


def crowd_dict(st: Any) -> dict[str, Any]:
    """A study row's crowd settings, JSON-ready."""
    share = st.min_watch_share
    return {"public": bool(st.public), "participant_params": st.participant_params or list(PROLIFIC_PARAMS),
            "quota": st.quota, "daily_cap": st.daily_cap, "min_watch": min_watch_text(st.min_watch_s, share),
            "min_watch_s": st.min_watch_s, "min_watch_share": None if share is None or math.isnan(share) else share,
            "completion_code": st.completion_code or "", "completion_url": st.completion_url or "",
            "instructions": st.instructions or "", "require_desktop": bool(st.require_desktop),
            "allow_both_bad": bool(st.allow_both_bad), "criteria": st.criteria or [],
            "ask_reason": bool(st.ask_reason), "places": st.places, "return_url": st.return_url or ""}
