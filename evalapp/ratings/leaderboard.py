"""The leaderboard: Elo (paper), Elo over random orders, TrueSkill (paper), Bradley-Terry with intervals, counts,
win-rate matrices.

``build_leaderboard`` returns a JSON-ready dict (plain floats, ints, lists, None for "no data");
``format_leaderboard`` (``formats``) renders it as table | json | csv | markdown | latex. The web page,
``evalapp leaderboard`` and ``evalapp ratings`` all call these two, so every surface shows the same numbers.

Anchor rule: Elo and BT are shifted so that the anchor agent sits at exactly 1500 (the paper: VPT(bc) = 1500), and so
is every bootstrap round and every order of the Elo over orders, so the intervals are intervals of the gap to the
anchor. When the requested anchor is not among the agents, we anchor the agent whose name sorts first (Python string
order) among those with at least one judgment (or among all, if none has any) and say so in ``anchor.note``.

Small samples: below the minimums of ``minimums`` a number is withheld (None) and the row's ``too_few`` says
"too few judgments (n = ...)", which every surface prints in its place.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ._validate import check_judgments
from .bradley_terry import BTResult, bt_with_intervals, observed_win_matrix, predicted_win_matrix
from .defaults import ELO_ORDERS, TIES_MODELS
from .elo import anchor_shift, elo_over_orders, online_elo
from .formats import FORMATS, format_leaderboard
from .minimums import (MIN_AGENT_JUDGMENTS, MIN_POSITION_JUDGMENTS, MIN_WIN_RATE_GAMES, enough, minimums,
                       minimums_note, provisional, provisional_note, too_few)
from .glicko2 import glicko2_ratings
from .trueskill_rating import trueskill_ratings

__all__ = ["build_leaderboard", "format_leaderboard", "choose_anchor", "board_notes", "FORMATS", "ELO_ORDERS",
           "TIES_MODELS"]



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
                left: ArrayLike | None = None, elo_orders: int = ELO_ORDERS,
                ties_model: str = "half") -> tuple[list[dict], BTResult]:
    K = len(agent_names)
    elo = online_elo(a, b, score, K, k=elo_k)
    if anchor_idx is not None:
        elo = anchor_shift(elo, anchor_idx, anchor_value)
    mu, sig = trueskill_ratings(a, b, score, K)
    glicko = glicko2_ratings(a, b, score, K)
    glicko_r = anchor_shift(glicko.rating, anchor_idx, anchor_value) if anchor_idx is not None else glicko.rating
    games = np.bincount(a, minlength=K) + np.bincount(b, minlength=K)
    wins = np.bincount(a, weights=score == 1.0, minlength=K) + np.bincount(b, weights=score == 0.0, minlength=K)
    losses = np.bincount(a, weights=score == 0.0, minlength=K) + np.bincount(b, weights=score == 1.0, minlength=K)
    ties = games - wins - losses
    # the position term only from enough sided judgments: below that it is the ridge's limit, not an estimate
    sided = left is not None and enough(len(a), MIN_POSITION_JUDGMENTS)
    bt = bt_with_intervals(a, b, score, K, rng=rng, rounds=bootstrap, anchor_index=anchor_idx,
                           anchor_value=anchor_value, left=left if sided else None, ties=ties_model)
    orders = elo_over_orders(a, b, score, K, rng, orders=elo_orders, k=elo_k, anchor_index=anchor_idx,
                             anchor_value=anchor_value) if elo_orders > 0 else None
    rows = []
    # every BT interval is of the gap to the anchor: an anchor with too few judgments makes all of them its noise
    anchor_games = int(games[anchor_idx]) if anchor_idx is not None else None
    anchor_short = anchor_games is not None and not enough(anchor_games, MIN_AGENT_JUDGMENTS)
    for k, name in enumerate(agent_names):
        g = int(games[k])
        has = g > 0
        spread = enough(g, MIN_AGENT_JUDGMENTS)  # intervals of any kind
        bt_spread = spread and not anchor_short
        rate = enough(g, MIN_WIN_RATE_GAMES)
        withheld = {}
        if not spread and k != anchor_idx:  # the anchor's BT is its value by definition, not an estimate
            withheld["bt"] = too_few(g)
        if not spread:
            withheld["intervals"] = too_few(g)
        elif anchor_short:
            withheld["intervals"] = (f"the anchor {agent_names[anchor_idx]} has too few judgments "
                                     f"(n = {anchor_games})")
        if not rate:
            withheld["win_rate"] = too_few(g)
        rows.append({
            "name": name,
            "elo": _f(elo[k], 2),
            "elo_median": _f(orders.median[k], 2) if orders is not None and has else None,
            "elo_low": _f(orders.low[k], 2) if orders is not None and spread else None,
            "elo_high": _f(orders.high[k], 2) if orders is not None and spread else None,
            "trueskill_mu": _f(mu[k], 3),
            "trueskill_sigma": _f(sig[k], 3),
            "glicko2": _f(glicko_r[k], 2),
            "glicko2_rd": _f(glicko.rd[k], 2),
            "glicko2_volatility": _f(glicko.volatility[k], 5),
            "games": g,
            "wins": int(wins[k]),
            "losses": int(losses[k]),
            "ties": int(ties[k]),
            "win_rate": _f((wins[k] + 0.5 * ties[k]) / g, 4) if rate else None,
            "bt": _f(bt.ratings[k], 2) if spread or k == anchor_idx else None,
            "bt_ci_low": _f(bt.ci_low[k], 2) if bt_spread else None,
            "bt_ci_high": _f(bt.ci_high[k], 2) if bt_spread else None,
            "rank_low": int(bt.rank_low[k]) if bt_spread else None,
            "rank_high": int(bt.rank_high[k]) if bt_spread else None,
            "holds_unless": None,
            "provisional": provisional(g, bt.ci_low[k] if bt_spread else None, bt.ci_high[k] if bt_spread else None,
                                       k == anchor_idx),
            "too_few": withheld,
        })
    rows.sort(key=lambda r: (-(r["elo"] if r["elo"] is not None else -1e300), r["name"]))
    return rows, bt


def _settled(rows: list[dict]) -> bool:
    """True when, ordered by BT, the intervals of every two adjacent agents (with judgments) are disjoint; never
    while an agent with judgments has too few of them for an interval."""
    rs = [r for r in rows if r["games"] > 0]
    if len(rs) < 2 or any(r["bt_ci_low"] is None for r in rs):
        return False
    rs.sort(key=lambda r: -r["bt"])
    return all(hi["bt_ci_low"] > lo["bt_ci_high"] for hi, lo in zip(rs, rs[1:]))


def _matrix(m: ArrayLike, games: ArrayLike | None = None) -> list[list[float | None]]:
    """Rounded cells; with ``games``, a cell of a pair with fewer than MIN_WIN_RATE_GAMES games is None."""
    m = np.asarray(m, dtype=np.float64)
    if games is not None:
        m = np.where(np.asarray(games) >= MIN_WIN_RATE_GAMES, m, np.nan)
    return [[_f(x, 4) for x in row] for row in m]


def _position(left: ArrayLike | None, bt: BTResult) -> dict | None:
    """The position effect entry: None without sides; the number only from MIN_POSITION_JUDGMENTS on."""
    if left is None:
        return None
    n = int(np.asarray(left).shape[0])
    if bt.position_effect is None:
        return {"elo": None, "ci_low": None, "ci_high": None, "judgments": n, "too_few": too_few(n)}
    return {"elo": _f(bt.position_effect, 2), "ci_low": _f(bt.position_ci[0], 2) if bt.position_ci else None,
            "ci_high": _f(bt.position_ci[1], 2) if bt.position_ci else None, "judgments": n, "too_few": None}


def _style(rows: list[dict], agent_names: Sequence[str], a: np.ndarray, b: np.ndarray, score: np.ndarray,
           covariates: dict[str, ArrayLike], anchor_idx: int | None, anchor_value: float, bootstrap: int,
           rng: np.random.Generator) -> dict:
    """Style-controlled BT: adds "style_bt", "style_ci_low", "style_ci_high" to the rows (withheld as "bt" and
    "intervals" are) and returns the board's "style" object."""
    from .style import style_with_intervals

    res = style_with_intervals(a, b, score, len(agent_names), covariates, rng=rng, rounds=bootstrap,
                               anchor_index=anchor_idx, anchor_value=anchor_value)
    index = {n: k for k, n in enumerate(agent_names)}
    for r in rows:
        k = index[r["name"]]
        shown = r["bt"] is not None
        spread = "intervals" not in r["too_few"]
        r["style_bt"] = _f(res.ratings[k], 2) if shown else None
        r["style_ci_low"] = _f(res.ci_low[k], 2) if spread else None
        r["style_ci_high"] = _f(res.ci_high[k], 2) if spread else None
    cov = {name: {"coef": _f(res.coef[c], 4), "ci_low": _f(res.coef_ci[c, 0], 4) if bootstrap > 0 else None,
                  "ci_high": _f(res.coef_ci[c, 1], 4) if bootstrap > 0 else None}
           for c, name in enumerate(res.names)}
    return {"covariates": cov, "not_fitted": dict(res.not_fitted), "unit": "logit", "cells": res.cells}


def _robustness(rows: list[dict], agent_names: Sequence[str], a: np.ndarray, b: np.ndarray,
                score: np.ndarray) -> list[dict]:
    """The audit over the agents with BT intervals (enough judgments), ranked by BT; sets each row's
    "holds_unless" (None for the last, and for agents outside the ranking)."""
    from .robustness import ranking_robustness

    index = {n: k for k, n in enumerate(agent_names)}
    ranked = [index[r["name"]] for r in rows if r["bt_ci_low"] is not None]
    if len(ranked) < 2:
        return []
    audit = ranking_robustness(a, b, score, len(agent_names), agents=ranked)
    by_name = {r["name"]: r for r in rows}
    out = []
    for rank, p in enumerate(audit, start=1):
        by_name[agent_names[p.above]]["holds_unless"] = p.drop
        out.append({"rank": rank, "above": agent_names[p.above], "below": agent_names[p.below], "drop": p.drop,
                    "estimate": p.estimate, "of": int(a.shape[0])})
    return out


def robustness_note(audit: list[dict], n: int) -> str:
    """"Robustness ...: rank 1 holds unless 37 of 1,512 judgments are dropped; ..." (the footer line)."""
    parts = [f"rank {x['rank']} holds unless {x['drop']:,} of {n:,} judgments are dropped" if x["drop"] is not None
             else f"rank {x['rank']}: no swapping set found" for x in audit]
    return ("Robustness (BT ranking; the fewest judgments found whose removal swaps each adjacent pair, confirmed by "
            "a refit): " + "; ".join(parts))


def style_note(style: dict) -> str:
    """The footer line of the style control: each covariate's coefficient [interval] and what was not fitted."""
    parts = [f"{name} {c['coef']:+.3f}" + (f" [{c['ci_low']:+.3f}, {c['ci_high']:+.3f}]" if c["ci_low"] is not None
                                           else "") for name, c in style["covariates"].items()]
    out = ("Style control (BT with covariates; controlled ratings hold every covariate at 0, intervals anchored "
           "round by round): coefficients in logits: " + ("; ".join(parts) or "none fitted"))
    if style["not_fitted"]:
        out += "; not fitted: " + "; ".join(f"{k} ({v})" for k, v in style["not_fitted"].items())
    return out


def board_notes(anchor: str | None, anchor_value: float, bootstrap: int, elo_orders: int, elo_k: float,
                level: float = 0.95) -> dict[str, str]:
    """The footer lines every surface prints: how the intervals and the Elo over orders were made, and the
    minimums. ``anchor``: the anchored agent's name (None: no agents)."""
    at = f"{anchor} = {anchor_value:g}" if anchor is not None else f"mean = {anchor_value:g}"
    if bootstrap > 0:
        gap = " (intervals of the gap to the anchor)" if anchor is not None else ""
        intervals = (f"Intervals: {level:.0%} bootstrap ({bootstrap} rounds), each round anchored at {at}{gap}; "
                     "rank intervals from the same rounds")
    else:
        intervals = "Intervals: none (0 bootstrap rounds)"
    if elo_orders > 0:
        orders = (f"Elo (K = {elo_k:g}) is the paper's online Elo in judging order; Elo over orders: its median "
                  f"[{level:.0%} range] over {elo_orders} random orders of the same judgments, each anchored at {at}")
    else:
        orders = f"Elo (K = {elo_k:g}) is the paper's online Elo in judging order; Elo over orders: not computed"
    return {"intervals": intervals, "elo_orders": orders, "minimums": minimums_note(), "provisional": provisional_note()}


def build_leaderboard(agent_names: list[str], a: ArrayLike, b: ArrayLike, score: ArrayLike,
                      anchor: str | None = "VPT(bc)",
                      groups: list[str] | None = None, bootstrap: int = 1000, rng: np.random.Generator | None = None,
                      anchor_value: float = 1500.0, left: ArrayLike | None = None, elo_k: float = 8.0,
                      elo_orders: int = ELO_ORDERS, ties: str = "half",
                      style: dict[str, ArrayLike] | None = None, robustness: bool = True) -> dict:
    """Everything the leaderboard shows, JSON-ready.

    agent_names: list[str] of K names (index = agent id in a, b); a, b: int64[n]; score: float64[n] in {1, 0, 0.5};
    groups: optional list[str] of n task-group names (one per judgment) -> per-group tables and win-rate matrices;
    bootstrap: BT bootstrap rounds (0 = no intervals); rng: seeded Generator (default seed 0, so output is stable);
    left: optional bool[n] (a shown on the left) -> the position effect; elo_orders: random orders for the Elo
    over orders (0: not computed); ties: "half" (BT: a tie is half a win) or "davidson" (the BT column is the
    Davidson model's, and "nu", "nu_ci_low", "nu_ci_high" give its tie parameter); style: optional covariates
    {name: float64[n]} (``style.style_covariates``) -> style-controlled BT: rows get "style_bt", "style_ci_low",
    "style_ci_high" and the board a "style" object (each covariate's coefficient and interval); robustness: the
    audit of ``robustness.py`` -> "robustness": [{"rank", "above", "below", "drop", "estimate", "of"}] (how many
    judgments must be dropped to swap each adjacent pair of the BT ranking) and each row's "holds_unless".
    Returns {"anchor": {"agent", "rating", "requested", "note"}, "agents": [...sorted by Elo desc...],
    "groups": {group: [...]}, "win_rate_matrix": {"agents", "overall", "predicted", "games", "by_group",
    "games_by_group", "min_games"}, "position_effect": {"elo", "ci_low", "ci_high", "judgments", "too_few"} | None,
    "settled": bool, "judgments": n, "bootstrap": rounds, "elo_orders": orders, "minimums": {...},
    "notes": {"intervals", "elo_orders", "minimums"}}. A number withheld for too few judgments is None, and the
    row's "too_few" says why ({"bt" | "intervals" | "win_rate": "too few judgments (n = ...)"}).
    """
    K = len(agent_names)
    if K == 0:
        return {"anchor": {"agent": None, "rating": float(anchor_value), "requested": anchor, "note": "no agents"},
                "agents": [], "groups": {}, "win_rate_matrix": {"agents": [], "overall": [], "predicted": [],
                                                                "games": [], "by_group": {}, "games_by_group": {},
                                                                "min_games": MIN_WIN_RATE_GAMES},
                "position_effect": None, "robustness": None, "ties": ties, "nu": None, "nu_ci_low": None, "nu_ci_high": None,
                "settled": False, "judgments": 0, "bootstrap": int(bootstrap),
                "elo_orders": int(elo_orders), "minimums": minimums(),
                "notes": board_notes(None, anchor_value, bootstrap, elo_orders, elo_k)}
    a, b, score, K = check_judgments(a, b, score, K)
    rng = np.random.default_rng(0) if rng is None else rng
    games = np.bincount(a, minlength=K) + np.bincount(b, minlength=K)
    anchor_idx, note = choose_anchor(list(agent_names), games, anchor)
    rows, bt = _agent_rows(agent_names, a, b, score, anchor_idx, anchor_value, bootstrap, rng, elo_k, left,
                           elo_orders, ties)
    obs, obs_games = observed_win_matrix(a, b, score, K)
    anchor_name = agent_names[anchor_idx] if anchor_idx is not None else None
    board = {
        "anchor": {"agent": anchor_name, "rating": float(anchor_value), "requested": anchor, "note": note},
        "agents": rows,
        "groups": {},
        "win_rate_matrix": {"agents": list(agent_names), "overall": _matrix(obs, obs_games),
                            "predicted": _matrix(predicted_win_matrix(bt.ratings)),
                            "games": obs_games.tolist(), "by_group": {}, "games_by_group": {},
                            "min_games": MIN_WIN_RATE_GAMES},
        "position_effect": _position(left, bt),
        "style": None,
        "ties": bt.ties,
        "nu": _f(bt.nu, 4),
        "nu_ci_low": _f(bt.nu_ci[0], 4) if bt.nu_ci else None,
        "nu_ci_high": _f(bt.nu_ci[1], 4) if bt.nu_ci else None,
        "settled": _settled(rows),
        "judgments": int(a.shape[0]),
        "bootstrap": int(bootstrap),
        "elo_orders": int(elo_orders),
        "minimums": minimums(),
        "notes": board_notes(anchor_name, anchor_value, bootstrap, elo_orders, elo_k),
    }
    board["robustness"] = _robustness(rows, agent_names, a, b, score) if robustness else None
    if board["robustness"]:
        board["notes"]["robustness"] = robustness_note(board["robustness"], int(a.shape[0]))
    if style is not None:
        board["style"] = _style(rows, agent_names, a, b, score, style, anchor_idx, anchor_value, bootstrap, rng)
        board["notes"]["style"] = style_note(board["style"])
    if groups is not None:
        g = np.asarray(groups, dtype=object)
        if g.shape[0] != a.shape[0]:
            raise ValueError(f"groups must have one entry per judgment ({a.shape[0]}), got {g.shape[0]}")
        for name in sorted(set(g.tolist())):
            m = g == name
            gl = None if left is None else np.asarray(left, dtype=bool)[m]
            grows, _ = _agent_rows(agent_names, a[m], b[m], score[m], anchor_idx, anchor_value, bootstrap, rng,
                                   elo_k, gl, elo_orders, ties)
            board["groups"][name] = grows
            rate, n_pair = observed_win_matrix(a[m], b[m], score[m], K)
            board["win_rate_matrix"]["by_group"][name] = _matrix(rate, n_pair)
            board["win_rate_matrix"]["games_by_group"][name] = n_pair.tolist()
    return board
