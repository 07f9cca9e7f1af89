"""Leaderboards: which judgments count (a study, a task group, excluded annotators out), adapted to the arrays
``evalapp.ratings`` rates.

Sides and a/b: the annotator saw *left* and *right* (randomised when served). For the ratings, a is the agent whose
name sorts first in the pair and b the other (``left`` records whether a was shown on the left, so the position
effect can be measured); score 1 = a won, 0 = b won, 0.5 = tie.

The rating code (NumPy, SciPy, numba) is imported where it is used, so that the app and the CLI start without it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .. import errors
from ..store import judgments as rows_sql
from ..store import studies as study_rows
from ..store.db import Database
from ..store.judgments import JudgmentRow
from ..suggest import did_you_mean

__all__ = ["LeaderboardError", "JudgmentArrays", "judgment_rows", "to_arrays", "leaderboard_arrays", "leaderboard",
           "empty_leaderboard", "elo_over_time", "style_covariates_of", "seed_difficulty"]


class LeaderboardError(errors.NotFound):
    """A filter that matches nothing known (unknown study or group); the message says what exists."""


@dataclass(frozen=True)
class JudgmentArrays:
    """The arrays ``evalapp.ratings`` takes. n judgments, K agents."""

    agent_names: list[str]  # K names, sorted; index = agent index in a, b
    a: np.ndarray  # int64[n]
    b: np.ndarray  # int64[n]
    score: np.ndarray  # float64[n]: 1 = a won, 0 = b won, 0.5 tie
    left: np.ndarray  # bool[n]: a was shown on the left
    groups: list[str]  # n task-group names
    judgment_ids: np.ndarray  # int64[n], increasing (judging order)
    video_a: np.ndarray | None = None  # int64[n]: the video of agent a in each judgment
    video_b: np.ndarray | None = None  # int64[n]: the video of agent b


def _study_id(db: Database, study: Optional[str]) -> Optional[int]:
    if study is None:
        return None
    sid = study_rows.study_id(db, study)
    if sid is None:
        names = study_rows.study_names(db)
        hint = did_you_mean(study, names, n=3) or f"; studies: {', '.join(names) or 'none'}"
        raise LeaderboardError(f"unknown study {study!r}{hint}")
    return sid


def _check_group(db: Database, group: Optional[str]) -> None:
    if group is None:
        return
    groups = rows_sql.task_groups(db)
    if group not in groups:
        raise LeaderboardError(f"unknown task group {group!r}{did_you_mean(group, groups)} "
                               f"(groups: {', '.join(groups)})")


def judgment_rows(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                  include_excluded: bool = False) -> list[JudgmentRow]:
    """De-blinded judgments in judging order. Raises :class:`LeaderboardError` for an unknown study/group."""
    sid = _study_id(db, study)
    _check_group(db, group)
    return rows_sql.judgment_rows_of(db, sid, group, include_excluded)


def to_arrays(rows: list[JudgmentRow], agents: Optional[list[str]] = None) -> JudgmentArrays:
    """Rows -> rating arrays. Pairs of one agent with itself carry no information and are left out."""
    rows = [r for r in rows if r.agent_left != r.agent_right]
    names = sorted(set(agents or []) | {r.agent_left for r in rows} | {r.agent_right for r in rows})
    index = {n: i for i, n in enumerate(names)}
    n = len(rows)
    return JudgmentArrays(
        agent_names=names,
        a=np.fromiter((index[r.agent_a] for r in rows), dtype=np.int64, count=n),
        b=np.fromiter((index[r.agent_b] for r in rows), dtype=np.int64, count=n),
        score=np.fromiter((r.score_a for r in rows), dtype=np.float64, count=n),
        left=np.fromiter((r.a_on_left for r in rows), dtype=bool, count=n),
        groups=[r.group for r in rows],
        judgment_ids=np.fromiter((r.id for r in rows), dtype=np.int64, count=n),
        video_a=np.fromiter((r.video_left_id if r.a_on_left else r.video_right_id for r in rows), dtype=np.int64,
                            count=n),
        video_b=np.fromiter((r.video_right_id if r.a_on_left else r.video_left_id for r in rows), dtype=np.int64,
                            count=n),
    )


def leaderboard_arrays(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                       include_excluded: bool = False) -> JudgmentArrays:
    """The arrays for one leaderboard (study and/or task group), agents = competitors + those judged."""
    rows = judgment_rows(db, study, group, include_excluded)
    return to_arrays(rows, rows_sql.competitors(db, study, group))


def leaderboard(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                anchor: Optional[str] = "VPT(bc)", bootstrap: int = 1000, include_excluded: bool = False,
                anchor_value: float = 1500.0, elo_k: float = 8.0, seed: int = 0, elo_orders: int = 100,
                ties: str = "half", style_control: bool = False) -> dict:
    """The leaderboard dict of :func:`evalapp.ratings.leaderboard.build_leaderboard`, plus the filters used.

    JSON: ``{"anchor": {"agent", "rating", "requested", "note"}, "agents": [{"name", "elo", "elo_median",
    "elo_low", "elo_high", "trueskill_mu", "trueskill_sigma", "games", "wins", "losses", "ties", "win_rate", "bt",
    ..., "too_few"}], "groups": {...}, "win_rate_matrix": {...}, "notes": {...},
    "filters": {"study", "group", "include_excluded"}}``. Seeded: same data, same output.
    """
    from ..ratings.leaderboard import build_leaderboard

    arr = leaderboard_arrays(db, study, group, include_excluded)
    if not arr.agent_names:  # a fresh instance: nothing to rate yet, same shape as a real board
        return empty_leaderboard(anchor, anchor_value, bootstrap, study, group, include_excluded)
    board = build_leaderboard(arr.agent_names, arr.a, arr.b, arr.score, anchor=anchor, groups=arr.groups,
                              bootstrap=bootstrap, rng=np.random.default_rng(seed), anchor_value=anchor_value,
                              left=arr.left, elo_k=elo_k, elo_orders=elo_orders, ties=ties,
                              style=style_covariates_of(db, arr) if style_control else None)
    board["filters"] = {"study": study, "group": group, "include_excluded": include_excluded}
    return board


def seed_difficulty(facts: dict[int, tuple[str, int, Optional[int], Optional[int]]]) -> dict[tuple[str, int], float]:
    """{(task, world seed): the mean programmatic level of all videos on it} over the videos whose level is known."""
    sums: dict[tuple[str, int], list[float]] = {}
    for task, _, seed, level in facts.values():
        if seed is not None and level is not None:
            acc = sums.setdefault((task, seed), [0.0, 0.0])
            acc[0] += level
            acc[1] += 1
    return {k: total / n for k, (total, n) in sums.items()}


def style_covariates_of(db: Database, arr: JudgmentArrays) -> dict[str, np.ndarray]:
    """Style-control covariates of a leaderboard's judgments: the side, the two videos' lengths (frames) and the
    difficulty of each video's world seed (NaN, so 0, where a seed or its levels are unknown)."""
    from ..ratings.style import style_covariates

    facts = rows_sql.video_style_facts(db)
    diff = seed_difficulty(facts)

    def column(videos: np.ndarray, pick: int) -> np.ndarray:
        return np.array([facts[v][pick] if v in facts and facts[v][pick] else np.nan for v in videos.tolist()],
                        dtype=np.float64)

    def hardness(videos: np.ndarray) -> np.ndarray:
        return np.array([diff.get((facts[v][0], facts[v][2]), np.nan) if v in facts else np.nan
                         for v in videos.tolist()], dtype=np.float64)

    return style_covariates(len(arr.a), left=arr.left, frames_a=column(arr.video_a, 1),
                            frames_b=column(arr.video_b, 1), difficulty_a=hardness(arr.video_a),
                            difficulty_b=hardness(arr.video_b))


def empty_leaderboard(anchor: Optional[str], anchor_value: float, bootstrap: int, study: Optional[str] = None,
                      group: Optional[str] = None, include_excluded: bool = False) -> dict:
    """The leaderboard of an instance without agents (no videos, no judgments): the rating code's empty board,
    with a note that says what to do."""
    from ..ratings.leaderboard import build_leaderboard

    board = build_leaderboard([], [], [], [], anchor=anchor, bootstrap=bootstrap, anchor_value=anchor_value)
    board["anchor"]["note"] = "no agents yet: import videos (`evalapp import`) or run `evalapp up` (demo rollouts)"
    board["filters"] = {"study": study, "group": group, "include_excluded": include_excluded}
    return board


def elo_over_time(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                  anchor: Optional[str] = "VPT(bc)", anchor_value: float = 1500.0, elo_k: float = 8.0,
                  include_excluded: bool = False) -> tuple[list[str], np.ndarray, Optional[str]]:
    """(agent names, Elo after each judgment (n, K) with the anchor held at ``anchor_value``, anchor used)."""
    from ..ratings.elo import elo_history
    from ..ratings.leaderboard import choose_anchor

    arr = leaderboard_arrays(db, study, group, include_excluded)
    K = len(arr.agent_names)
    if K == 0 or arr.a.shape[0] == 0:
        return arr.agent_names, np.zeros((0, K)), None
    hist = elo_history(arr.a, arr.b, arr.score, K, k=elo_k)  # (n, K)
    games = np.bincount(arr.a, minlength=K) + np.bincount(arr.b, minlength=K)
    idx, _ = choose_anchor(arr.agent_names, games, anchor)
    if idx is not None:
        hist = hist - hist[:, idx:idx + 1] + anchor_value
    return arr.agent_names, hist, arr.agent_names[idx] if idx is not None else None
