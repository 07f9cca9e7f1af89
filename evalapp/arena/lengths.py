"""How a study pairs videos of different lengths, per task: ``pad``, ``trim`` or ``equal``.

* ``pad`` (the default): two videos of different lengths are served at the longer's length, the shorter holding its
  last frame with an "episode ended" mark (drawn the same for every agent: it tells only that the episode ended).
* ``trim``: both are served at the shorter's length.
* ``equal``: only videos of the task's *judged length* (the frame count most of the study's agents have videos of)
  are paired; others are not served in the study.

Why pad by default: an episode ends when it ends (a person presses Finish, a real Minecraft recording stops), and a
rule that pairs only equal lengths serves nothing where two agents' videos never happen to match. The padded file is
written by the serving format's one encoder, so two served files of a pair stay byte-for-byte alike outside the
pictures (``evalapp.media.fitted``).

A study stores ``{"*": rule, task id: rule}`` (``Study.length_rules``; None is ``pad`` everywhere). Written on the
command line as ``pad``, or ``pad,collect_wood=trim``.
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping, Optional

from .. import errors
from ..suggest import close_matches

__all__ = ["RULES", "DEFAULT_RULE", "LengthRuleError", "parse_length_rules", "rule_for", "served_frames",
           "level_at", "describe_rules", "serving_gaps"]

# Videos whose stored per-step rewards are the rubric levels gained that step: the embedded world's episodes (an
# agent's rollout, a person's /play). An imported recording's rewards are its own environment's, not levels.
LEVEL_REWARD_SOURCES = ("rollout", "play")

RULES = ("pad", "trim", "equal")
DEFAULT_RULE = "pad"


class LengthRuleError(errors.InvalidInput):
    """A length rule that is not pad, trim or equal, or names a task the instance does not have."""


def _rule(word: str, where: str) -> str:
    word = word.strip().lower()
    if word not in RULES:
        close = close_matches(word, RULES, n=1, cutoff=0.5)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise LengthRuleError(f"length: {where}{word!r} is not a rule (one of {', '.join(RULES)}).{hint}")
    return word


def parse_length_rules(value: Any, task_ids: Iterable[str]) -> Optional[dict[str, str]]:
    """``"pad"``, ``"pad,collect_wood=trim"`` or a dict -> ``{"*": rule, task: rule}``; None/"" -> None (pad)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    if isinstance(value, Mapping):
        items = [(str(k), str(v)) for k, v in value.items()]
    elif isinstance(value, str):
        items = []
        for part in (p.strip() for p in value.split(",")):
            if part:
                task, _, rule = part.rpartition("=")
                items.append((task.strip() or "*", rule))
    else:
        raise LengthRuleError("length: give pad, trim or equal, optionally per task (pad,collect_wood=trim)")
    known = set(task_ids)
    out: dict[str, str] = {}
    for task, rule in items:
        if task != "*" and task not in known:
            close = close_matches(task, known, n=1, cutoff=0.6)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise LengthRuleError(f"length: there is no task {task!r}.{hint}")
        out[task] = _rule(rule, "" if task == "*" else f"{task}: ")
    out.setdefault("*", DEFAULT_RULE)
    return out


def rule_for(rules: Optional[Mapping[str, str]], task_id: str) -> str:
    if not rules:
        return DEFAULT_RULE
    return rules.get(task_id) or rules.get("*") or DEFAULT_RULE


def describe_rules(rules: Optional[Mapping[str, str]]) -> str:
    """``pad`` or ``pad, collect_wood=trim``: what the study page and ``study list`` show."""
    rules = dict(rules or {})
    head = rules.pop("*", DEFAULT_RULE)
    return ", ".join([head] + [f"{t}={r}" for t, r in sorted(rules.items())])


def served_frames(rule: str, frames_a: int, frames_b: int) -> Optional[int]:
    """The length both videos of a pair are served at, or None where each is served as stored."""
    if frames_a == frames_b or rule == "equal":
        return None
    return max(frames_a, frames_b) if rule == "pad" else min(frames_a, frames_b)


def level_at(level: Optional[int], frames: int, cut: Optional[int], source: Optional[str], reset_frame: bool,
             rewards: Optional[list]) -> Optional[int]:
    """The programmatic level a video shows in its first ``cut`` frames (a trimmed pair): the final ``level`` less
    the levels gained at the steps cut off. None where it cannot be known: no level, or a cut video whose per-step
    rewards are not levels (``LEVEL_REWARD_SOURCES``) or were not kept. ``rewards``: [[step, reward], ...] (the
    steps whose reward was not 0); frame k shows the world after step k, or after step k - 1 with a reset frame."""
    if level is None or cut is None or cut >= frames:
        return level
    if source not in LEVEL_REWARD_SOURCES or rewards is None:
        return None
    shown = cut - (1 if reset_frame else 0)  # steps whose result is on screen in the first ``cut`` frames
    return int(round(level - sum(float(r) for step, r in rewards if int(step) >= shown)))


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def serving_gaps(counts: Mapping[str, Mapping[str, Mapping[int, int]]], agents: Optional[list[str]],
                 rules: Optional[Mapping[str, str]], judged: Mapping[str, int]) -> list[str]:
    """Why a task of the study serves no pair, one sentence per such task, with numbers.

    ``counts``: task -> agent name -> frames -> number of servable videos (the study's agents and tasks);
    ``agents``: the study's agents (None: all that have videos); ``judged``: task -> judged length (``equal``)."""
    out = []
    for task in sorted(counts):
        per_agent = counts[task]
        names = list(agents) if agents is not None else sorted(per_agent)
        rule = rule_for(rules, task)
        if rule == "equal" and task in judged:
            n = judged[task]
            have = {a: per_agent.get(a, {}).get(n, 0) for a in names}
            if sum(1 for v in have.values() if v) >= 2:
                continue
            parts = [f"{a} has {_plural(sum(per_agent.get(a, {}).values()), 'video')}, {have[a]} of the judged "
                     f"length ({n} frames)" for a in names]
            out.append(f"{task}: " + "; ".join(parts) + " (length rule equal: only videos of the judged length are "
                       "paired; use pad or trim to serve the others)")
            continue
        with_videos = [a for a in names if sum(per_agent.get(a, {}).values())]
        if len(with_videos) >= 2:
            continue
        parts = [f"{a} has {_plural(sum(per_agent.get(a, {}).values()), 'video')}" for a in names]
        out.append(f"{task}: " + ", ".join(parts) + " (a pair needs videos of 2 agents)")
    return out
