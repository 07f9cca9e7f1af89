"""Whether a vote was earned, and its richer parts: the minimum watch rule, the quota and daily cap, "both bad",
the per-criterion answers and the written reason. Run inside the judgment's write transaction
(:func:`evalapp.arena.judgments.submit_judgment`), so concurrent votes are counted one after another.

The watch rule is the server's: seconds since the pair was *served* (the assignment's own time), or each video's
reported play time (``watched_ms``, media time) against its length, with the report itself bounded by what the
served-at time allows at the page's fastest speed. A vote too early is a 409 saying how long is left.
"""
from __future__ import annotations

from datetime import datetime
from typing import Any, Optional

from .. import errors
from ..clock import day_start
from ..media.video_format import SERVING
from ..store import crowd as sql

__all__ = ["CRITERION_ANSWERS", "MAX_REASON", "MAX_RATE", "TooEarly", "QuotaMet", "DailyCapMet", "check_vote",
           "shortfall", "watch_record"]

CRITERION_ANSWERS = ("left", "right", "same")
MAX_REASON = 2000
MAX_RATE = 4.0  # the judging page's fastest speed: no video plays faster than this
SLACK_MS = 250  # the page stops a video a frame or two before its very end


class TooEarly(errors.Conflict):
    """A vote before the study's watch rule is met (409); the message says how long is left."""


class QuotaMet(errors.Conflict):
    """The annotator already made the study's quota of judgments (409)."""


class DailyCapMet(errors.EvalappError):
    """The annotator made the study's daily cap of judgments today (429)."""

    status = 429


class BadDetails(errors.InvalidInput):
    """Criteria answers or a reason the study does not take (400)."""


def shortfall(min_watch_s: Optional[float], share: Optional[float], durations_s: tuple[float, float],
              elapsed_ms: float, watched: dict[str, Optional[int]]) -> Optional[str]:
    """What a vote ``elapsed_ms`` after its pair was served, with the watch report ``watched``, lacks of the rule
    (``"2.4 s left"``, ``"left 0.9 s more"``), or None when it meets it. Also what completion re-checks each stored
    vote against (:func:`evalapp.arena.crowd.watch_record`)."""
    if min_watch_s:
        left_s = min_watch_s - elapsed_ms / 1000
        if left_s > 0:
            return f"{left_s:.1f} s left"
    if share:
        missing = []
        for side, dur in zip(("left", "right"), durations_s):
            need = share * dur * 1000 - SLACK_MS
            got = watched.get(side) or 0
            if got < need:
                missing.append(f"{side} {(need - got) / 1000:.1f} s more")
        floor_s = share * max(durations_s) / MAX_RATE - elapsed_ms / 1000
        if missing or floor_s > 0.05:
            return ", ".join(missing) or f"{floor_s:.1f} s more"
    return None


def watch_record(conn: Any, annotator_id: int, st: Any) -> Optional[str]:
    """None when every vote the annotator made in the study ``st`` meets its watch rule as it is now (or there is no
    rule); else what was short (``"2 of 3 pairs short of the watch rule (first: assignment 17, left 0.9 s
    more)"``). A rule tightened after some votes counts against them too: the code is for the rule announced. And a
    video the annotator's browser never asked for was not watched, whatever the page reported."""
    if not st.min_watch_s and not st.min_watch_share:
        return None
    votes = sql.watches(conn, annotator_id, st.id)
    short = [(w.assignment_id, lacking) for w in votes
             if (lacking := _never_loaded(w) or shortfall(
                 st.min_watch_s, st.min_watch_share, (w.left_duration_s, w.right_duration_s), w.elapsed_ms,
                 {"left": w.left_watched_ms, "right": w.right_watched_ms}))]
    if not short:
        return None
    return f"{len(short)} of {len(votes)} pairs short of the watch rule (first: assignment {short[0][0]}, {short[0][1]})"


def _never_loaded(w: sql.Watch) -> Optional[str]:
    missing = [side for side, loaded in zip(("left", "right"), w.loaded) if not loaded]
    return f"the {' and '.join(missing)} video never loaded" if missing else None


def _watch(rules: sql.VoteRules, watched: dict[str, Optional[int]], now: datetime) -> None:
    if not rules.min_watch_s and not rules.min_watch_share:
        return  # no rule: the report is stored as sent (it is only a figure then)
    elapsed_ms = max(0.0, (now - rules.served_at).total_seconds() * 1000)
    for side in ("left", "right"):
        w = watched.get(side)
        if w is not None and w > elapsed_ms * MAX_RATE + 1000:
            raise BadDetails(f"watched_ms.{side} ({w} ms) is more than could have played since the pair was served "
                             f"({elapsed_ms / 1000:.1f} s ago)")
    lacking = shortfall(rules.min_watch_s, rules.min_watch_share, (rules.left_duration_s, rules.right_duration_s),
                        elapsed_ms, watched)
    if lacking is not None and rules.min_watch_s:
        raise TooEarly(f"too early: this study asks you to watch each pair for {rules.min_watch_s:g} s; {lacking}")
    if lacking is not None:
        raise TooEarly(f"too early: play both videos to {rules.min_watch_share * 100:g}% of their length first "
                       f"({lacking})")


def _criteria(rules: sql.VoteRules, answers: Any) -> Optional[dict[str, str]]:
    asked = list(rules.criteria or [])
    if not asked:
        if answers:
            raise BadDetails("this study asks no per-criterion questions: leave criteria out")
        return None
    if not isinstance(answers, dict):
        raise BadDetails(f"criteria must be an object answering each question: {asked}")
    unknown = set(answers) - set(asked)
    if unknown:
        raise BadDetails(f"criteria: no question {sorted(map(str, unknown))[0][:80]!r} in this study (asked: {asked})")
    out = {}
    for q in asked:
        a = answers.get(q)
        if a not in CRITERION_ANSWERS:
            raise BadDetails(f"criteria: answer {q!r} with one of {', '.join(CRITERION_ANSWERS)}")
        out[q] = a
    return out


def _reason(rules: sql.VoteRules, reason: Any) -> Optional[str]:
    if reason is None or reason == "":
        if rules.ask_reason:
            raise BadDetails("this study asks for a reason with each vote: send reason (a sentence)")
        return None
    if not isinstance(reason, str):
        raise BadDetails("reason must be text")
    reason = reason.strip()
    if len(reason) > MAX_REASON:
        raise BadDetails(f"reason: at most {MAX_REASON} characters, got {len(reason)}")
    if rules.ask_reason and not reason:
        raise BadDetails("this study asks for a reason with each vote: send reason (a sentence)")
    return reason or None


def check_vote(conn: Any, assignment_id: int, annotator_id: int, outcome: str, watched: dict[str, Optional[int]],
               criteria: Any, reason: Any, now: datetime) -> dict[str, Any]:
    """The judgment's ``criteria`` and ``reason`` columns if the study's rules let this vote count; else TooEarly,
    QuotaMet, DailyCapMet or BadDetails (nothing stored)."""
    rules = sql.vote_rules(conn, assignment_id, SERVING.fps)
    if outcome == "both_bad" and not rules.allow_both_bad:
        raise BadDetails("this study has no 'both bad' answer: the outcome must be left or right (or tie if allowed)")
    values = {"criteria": _criteria(rules, criteria), "reason": _reason(rules, reason)}
    if rules.quota and sql.study_done(conn, annotator_id, rules.study_id) >= rules.quota:
        raise QuotaMet(f"you have made this study's {rules.quota} judgments: it is complete")
    if rules.daily_cap and sql.done_since(conn, annotator_id, rules.study_id, day_start(now)) >= rules.daily_cap:
        raise DailyCapMet(f"you have made this study's {rules.daily_cap} judgments for today: come back tomorrow")
    _watch(rules, watched, now)
    return values
