"""The leaderboard: Elo (paper), TrueSkill (paper), Bradley-Terry with intervals, counts, win-rate matrices.

``build_leaderboard`` returns a JSON-ready dict (plain floats, ints, lists, None for "no data"); ``format_leaderboard``
renders it as table | json | csv | markdown | latex. The web page, ``evalapp leaderboard`` and ``evalapp ratings`` all
call these two, so every surface shows the same numbers.

Anchor rule: Elo and BT are shifted so that the anchor agent sits at exactly 1500 (the paper: VPT(bc) = 1500). When the
requested anchor is not among the agents, we anchor the agent whose name sorts first (Python string order) among
those with at least one judgment (or among all, if none has any) and say so in ``anchor.note``.
"""
from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..escape import csv_cell, latex_text, markdown_text
from ._validate import check_judgments
from .bradley_terry import bt_with_intervals, observed_win_matrix, predicted_win_matrix
from .elo import anchor_shift, online_elo
from .trueskill_rating import trueskill_ratings

__all__ = ["build_leaderboard", "format_leaderboard", "choose_anchor", "FORMATS"]

FORMATS = ("table", "json", "csv", "markdown", "latex")


def _f(x: float | None, nd: int | None = None) -> float | None:
    """JSON-ready float: None for NaN/inf."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, nd) if nd is not None else x


def choose_anchor(agent_names: list[str], games: np.ndarray, requested: str | None) -> tuple[int | None, str | None]:
    """(anchor index, note). Index None only when there are no agents."""
    if not agent_names:
        return None, "no agents"
    if requested is not None and requested in agent_names:
        return agent_names.index(requested), None
    played = [n for n, g in zip(agent_names, games) if g > 0]
    name = sorted(played or agent_names)[0]
    why = "no anchor was requested" if requested is None else f'anchor agent "{requested}" is not among the agents'
    rule = "first by name among agents with judgments" if played else "first by name; no agent has judgments yet"
    return agent_names.index(name), f'{why}; anchored "{name}" ({rule}) instead'


def _agent_rows(agent_names: Sequence[str], a: np.ndarray, b: np.ndarray, score: np.ndarray,
                anchor_idx: int | None, anchor_value: float, bootstrap: int, rng: np.random.Generator, elo_k: float,
                left: ArrayLike | None = None):
    K = len(agent_names)
    elo = online_elo(a, b, score, K, k=elo_k)
    if anchor_idx is not None:
        elo = anchor_shift(elo, anchor_idx, anchor_value)
    mu, sig = trueskill_ratings(a, b, score, K)
    games = np.bincount(a, minlength=K) + np.bincount(b, minlength=K)
    wins = np.bincount(a, weights=score == 1.0, minlength=K) + np.bincount(b, weights=score == 0.0, minlength=K)
    losses = np.bincount(a, weights=score == 0.0, minlength=K) + np.bincount(b, weights=score == 1.0, minlength=K)
    ties = games - wins - losses
    bt = bt_with_intervals(a, b, score, K, rng=rng, rounds=bootstrap, anchor_index=anchor_idx,
                           anchor_value=anchor_value, left=left)
    rows = []
    for k, name in enumerate(agent_names):
        g = int(games[k])
        has = g > 0
        rows.append({
            "name": name,
            "elo": _f(elo[k], 2),
            "trueskill_mu": _f(mu[k], 3),
            "trueskill_sigma": _f(sig[k], 3),
            "games": g,
            "wins": int(wins[k]),
            "losses": int(losses[k]),
            "ties": int(ties[k]),
            "win_rate": _f((wins[k] + 0.5 * ties[k]) / g, 4) if has else None,
            "bt": _f(bt.ratings[k], 2) if has or k == anchor_idx else None,
            "bt_ci_low": _f(bt.ci_low[k], 2) if has else None,
            "bt_ci_high": _f(bt.ci_high[k], 2) if has else None,
            "rank_low": int(bt.rank_low[k]) if has else None,
            "rank_high": int(bt.rank_high[k]) if has else None,
        })
    rows.sort(key=lambda r: (-(r["elo"] if r["elo"] is not None else -1e300), r["name"]))
    return rows, bt


def _settled(rows: list[dict]) -> bool:
    """True when, ordered by BT, the intervals of every two adjacent agents (with judgments) are disjoint."""
    rs = [r for r in rows if r["bt_ci_low"] is not None]
    if len(rs) < 2:
        return False
    rs.sort(key=lambda r: -r["bt"])
    return all(hi["bt_ci_low"] > lo["bt_ci_high"] for hi, lo in zip(rs, rs[1:]))


def _matrix(m: ArrayLike) -> list[list[float | None]]:
    return [[_f(x, 4) for x in row] for row in np.asarray(m)]


def build_leaderboard(agent_names: list[str], a: ArrayLike, b: ArrayLike, score: ArrayLike,
                      anchor: str | None = "VPT(bc)",
                      groups: list[str] | None = None, bootstrap: int = 1000, rng: np.random.Generator | None = None,
                      anchor_value: float = 1500.0, left: ArrayLike | None = None, elo_k: float = 8.0) -> dict:
    """Everything the leaderboard shows, JSON-ready.

    agent_names: list[str] of K names (index = agent id in a, b); a, b: int64[n]; score: float64[n] in {1, 0, 0.5};
    groups: optional list[str] of n task-group names (one per judgment) -> per-group tables and win-rate matrices;
    bootstrap: BT bootstrap rounds (0 = no intervals); rng: seeded Generator (default seed 0, so output is stable);
    left: optional bool[n] (a shown on the left) -> the position effect.
    Returns {"anchor": {"agent", "rating", "requested", "note"}, "agents": [...sorted by Elo desc...],
    "groups": {group: [...]}, "win_rate_matrix": {"agents", "overall", "predicted", "games", "by_group"},
    "position_effect": {"elo", "ci_low", "ci_high"} | None, "settled": bool, "judgments": n, "bootstrap": rounds}.
    """
    K = len(agent_names)
    if K == 0:
        return {"anchor": {"agent": None, "rating": float(anchor_value), "requested": anchor, "note": "no agents"},
                "agents": [], "groups": {}, "win_rate_matrix": {"agents": [], "overall": [], "predicted": [],
                                                                "games": [], "by_group": {}},
                "position_effect": None, "settled": False, "judgments": 0, "bootstrap": int(bootstrap)}
    a, b, score, K = check_judgments(a, b, score, K)
    rng = np.random.default_rng(0) if rng is None else rng
    games = np.bincount(a, minlength=K) + np.bincount(b, minlength=K)
    anchor_idx, note = choose_anchor(list(agent_names), games, anchor)
    rows, bt = _agent_rows(agent_names, a, b, score, anchor_idx, anchor_value, bootstrap, rng, elo_k, left)
    obs, obs_games = observed_win_matrix(a, b, score, K)
    board = {
        "anchor": {"agent": agent_names[anchor_idx] if anchor_idx is not None else None,
                   "rating": float(anchor_value), "requested": anchor, "note": note},
        "agents": rows,
        "groups": {},
        "win_rate_matrix": {"agents": list(agent_names), "overall": _matrix(obs),
                            "predicted": _matrix(predicted_win_matrix(bt.ratings)),
                            "games": obs_games.tolist(), "by_group": {}},
        "position_effect": None,
        "settled": _settled(rows),
        "judgments": int(a.shape[0]),
        "bootstrap": int(bootstrap),
    }
    if bt.position_effect is not None:
        board["position_effect"] = {"elo": _f(bt.position_effect, 2),
                                    "ci_low": _f(bt.position_ci[0], 2) if bt.position_ci else None,
                                    "ci_high": _f(bt.position_ci[1], 2) if bt.position_ci else None}
    if groups is not None:
        g = np.asarray(groups, dtype=object)
        if g.shape[0] != a.shape[0]:
            raise ValueError(f"groups must have one entry per judgment ({a.shape[0]}), got {g.shape[0]}")
        for name in sorted(set(g.tolist())):
            m = g == name
            gl = None if left is None else np.asarray(left, dtype=bool)[m]
            grows, _ = _agent_rows(agent_names, a[m], b[m], score[m], anchor_idx, anchor_value, bootstrap, rng,
                                   elo_k, gl)
            board["groups"][name] = grows
            board["win_rate_matrix"]["by_group"][name] = _matrix(observed_win_matrix(a[m], b[m], score[m], K)[0])
    return board


# ---------------------------------------------------------------------------------------------- formatting

_COLUMNS = [("name", "Agent"), ("elo", "Elo"), ("trueskill_mu", "TS mu"), ("trueskill_sigma", "TS sigma"),
            ("bt", "BT"), ("bt_ci_low", "BT low"), ("bt_ci_high", "BT high"), ("rank_low", "Rank lo"),
            ("rank_high", "Rank hi"), ("games", "Games"), ("wins", "W"), ("losses", "L"), ("ties", "T"),
            ("win_rate", "Win rate")]


def _cell(v: str | int | float | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.1f}" if abs(v) >= 100 else f"{v:.3f}" if abs(v) < 1.0 else f"{v:.2f}"
    return str(v)


def format_leaderboard(board: dict, fmt: str = "table") -> str:
    """Render ``build_leaderboard``'s dict: "table" (aligned text), "json", "csv", "markdown" or "latex"."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if fmt == "json":
        return json.dumps(board, indent=2, allow_nan=False)
    rows = board["agents"]
    keys = [k for k, _ in _COLUMNS]
    heads = [h for _, h in _COLUMNS]
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(keys)
        for r in rows:
            w.writerow([csv_cell(r[k]) for k in keys])
        return buf.getvalue()
    cells = [[_cell(r[k]) for k in keys] for r in rows]
    anchor = board["anchor"]
    foot = [f"Anchor: {anchor['agent']} = {anchor['rating']:g}" + (f" ({anchor['note']})" if anchor.get("note") else ""),
            f"Ranking settled (adjacent BT intervals disjoint): {'yes' if board['settled'] else 'no'}"]
    if board.get("position_effect"):
        pe = board["position_effect"]
        foot.append(f"Position effect (left advantage): {_cell(pe['elo'])} Elo [{_cell(pe['ci_low'])}, "
                    f"{_cell(pe['ci_high'])}]")
    if fmt == "markdown":
        out = ["| " + " | ".join(heads) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(heads))) + "|"]
        out += ["| " + " | ".join(markdown_text(c) for c in row) + " |" for row in cells]
        return "\n".join(out + [""] + [f"_{markdown_text(f)}_" for f in foot]) + "\n"
    if fmt == "latex":
        out = [r"\begin{tabular}{l" + "r" * (len(heads) - 1) + "}", r"\toprule",
               " & ".join(latex_text(h) for h in heads) + r" \\", r"\midrule"]
        out += [" & ".join(latex_text(c) for c in row) + r" \\" for row in cells]
        out += [r"\bottomrule", r"\end{tabular}"] + ["% " + latex_text(f) for f in foot]
        return "\n".join(out) + "\n"
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(heads)]
    line = "  ".join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in enumerate(zip(heads, widths)))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths))) for row in cells]
    return "\n".join(out + [""] + foot) + "\n"
