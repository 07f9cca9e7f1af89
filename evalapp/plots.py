"""Leaderboard plots as PNG bytes (matplotlib, Agg): ratings bars, win-rate heatmap, Elo over judgments.

Why bytes and ``Figure`` objects instead of pyplot: the web layer serves these from request
threads, and pyplot's global state is not thread-safe; a ``Figure`` with its own Agg canvas is.
The same functions feed ``evalapp plot --out DIR`` and the admin ``/leaderboard`` page.
"""
from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")  # no display here or on servers; must precede any pyplot import elsewhere
# Names are data, not TeX: an agent called "m$\bogus{$x" must be drawn as written, not parsed as mathtext (which
# fails the whole figure). Set once here, not per label, because tick labels and legend entries are made at draw
# time, and not with rc_context, which is process-global and would race between the web's request threads.
matplotlib.rcParams["text.parse_math"] = False

import numpy as np  # noqa: E402 - after matplotlib.use, which must come first
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .errors import NotFound  # noqa: E402
from .store.db import Database  # noqa: E402

PLOT_FILES = ("ratings.png", "win_rates.png", "elo_history.png")
DPI = 100


def _png(fig: Figure) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    return buf.getvalue()


def _empty(fig: Figure, ax: Axes, message: str) -> bytes:
    ax.text(0.5, 0.5, message, ha="center", va="center", fontsize=12, transform=ax.transAxes)
    ax.set_axis_off()
    return _png(fig)


def ratings_bar_png(board: dict) -> bytes:
    """Elo (anchored) and TrueSkill mu ± sigma per agent, best on top, side by side."""
    rows = [r for r in board["agents"] if r.get("games")]
    fig = Figure(figsize=(10, 0.5 * max(len(rows), 2) + 1.6))
    ax_elo, ax_ts = fig.subplots(1, 2, sharey=True)
    if not rows:
        ax_ts.set_axis_off()
        return _empty(fig, ax_elo, "no judgments yet")
    rows = sorted(rows, key=lambda r: r["elo"])
    names = [r["name"] for r in rows]
    y = np.arange(len(rows))
    anchor = board.get("anchor") or {}
    base = float(anchor.get("rating") or 1500.0)
    elo = np.array([r["elo"] for r in rows], dtype=float)
    colors = ["#c44e52" if n == anchor.get("agent") else "#4c72b0" for n in names]
    ax_elo.barh(y, elo - base, left=base, color=colors)
    ax_elo.axvline(base, color="black", lw=0.8)
    # the Elo over random orders of the same judgments: its 95% range as a line, its median as a tick
    lo = np.array([np.nan if r.get("elo_low") is None else r["elo_low"] for r in rows], dtype=float)
    hi = np.array([np.nan if r.get("elo_high") is None else r["elo_high"] for r in rows], dtype=float)
    med = np.array([np.nan if r.get("elo_median") is None else r["elo_median"] for r in rows], dtype=float)
    has = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    if has.any():
        ax_elo.hlines(y[has], lo[has], hi[has], color="black", lw=1.2, label="95% range over random orders")
        ax_elo.plot(med[has], y[has], "|", color="black", ms=12, label="median over random orders")
        ax_elo.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=2, fontsize=8, frameon=False)
    for yi, v, a, b in zip(y, elo, lo, hi):  # the paper's number, beyond the range so that neither hides the other
        right = v >= base
        at = np.nanmax([v, b]) if right else np.nanmin([v, a])
        ax_elo.text(at, yi, f" {v:.0f} ", va="center", ha="left" if right else "right", fontsize=9)
    ends = np.concatenate([elo, lo[has], hi[has]])
    span = max(float(np.max(np.abs(ends - base))), 10.0) * 1.35
    ax_elo.set_xlim(base - span, base + span)
    ax_elo.set_yticks(y, names)
    ax_elo.set_xlabel(f"Elo (K=8, {anchor.get('agent')} = {base:g})")
    mu = np.array([r["trueskill_mu"] for r in rows], dtype=float)
    sig = np.array([r["trueskill_sigma"] for r in rows], dtype=float)
    ax_ts.errorbar(mu, y, xerr=sig, fmt="o", color="#55a868", capsize=4)
    for yi, m, s in zip(y, mu, sig):
        ax_ts.text(m, yi + 0.18, f"{m:.1f}±{s:.1f}", ha="center", fontsize=8)
    ax_ts.set_xlabel("TrueSkill μ ± σ")
    fig.suptitle(f"Ratings from {board.get('judgments', 0)} judgments")
    return _png(fig)


def win_rate_heatmap_png(board: dict, group: Optional[str] = None) -> bytes:
    """Observed win rate of the row agent against the column agent (ties as half), with game counts."""
    wm = board["win_rate_matrix"]
    names = list(wm["agents"])
    matrix = wm["by_group"].get(group) if group is not None else wm["overall"]
    fig = Figure(figsize=(1.1 * max(len(names), 3) + 2.5, 0.9 * max(len(names), 3) + 1.5))
    ax = fig.subplots()
    counts = wm.get("games") if group is None else (wm.get("games_by_group") or {}).get(group)
    games = np.asarray(counts, dtype=float) if counts else None
    few = int(wm.get("min_games") or 0)
    judged = games is not None and bool(np.any(games > 0))
    if not names or matrix is None or (all(v is None for row in matrix for v in row) and not judged):
        return _empty(fig, ax, "no judgments yet")
    m = np.array([[np.nan if v is None else v for v in row] for row in matrix], dtype=float)
    cmap = matplotlib.colormaps["RdYlGn"].with_extremes(bad="#eeeeee")
    im = ax.imshow(np.ma.masked_invalid(m), cmap=cmap, vmin=0.0, vmax=1.0)
    ax.set_xticks(range(len(names)), names, rotation=35, ha="right")
    ax.set_yticks(range(len(names)), names)
    for i in range(len(names)):
        for j in range(len(names)):
            if not math.isnan(m[i, j]):
                label = f"{m[i, j]:.2f}" + (f"\n({int(games[i, j])})" if games is not None else "")
                ax.text(j, i, label, ha="center", va="center", fontsize=8)
            elif i != j and games is not None and games[i, j] < few:  # withheld: too few games of the pair
                ax.text(j, i, f"too few\n(n = {int(games[i, j])})", ha="center", va="center", fontsize=7,
                        color="#555555")
    fig.colorbar(im, ax=ax, label="win rate (row vs column)")
    ax.set_title("Win rate" + (f" — {group}" if group else " — all tasks"))
    return _png(fig)


def elo_history_png(agent_names: list[str], history: np.ndarray, anchor: Optional[str],
                    anchor_value: float = 1500.0) -> bytes:
    """Elo of each agent after each judgment (``history``: (n, K)), the anchor held at ``anchor_value``."""
    fig = Figure(figsize=(10, 5))
    ax = fig.subplots()
    if history.shape[0] == 0:
        return _empty(fig, ax, "no judgments yet")
    x = np.arange(1, history.shape[0] + 1)
    for k, name in enumerate(agent_names):
        ax.plot(x, history[:, k], label=name, lw=2.0 if name == anchor else 1.4,
                ls="--" if name == anchor else "-")
    ax.set_xlabel("judgments (in the order made)")
    ax.set_ylabel(f"Elo ({anchor} = {anchor_value:g})")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    ax.set_title("Elo after each judgment")
    return _png(fig)


def leaderboard_plots(db: Database, study: Optional[str] = None, group: Optional[str] = None,
                      anchor: Optional[str] = "VPT(bc)", board: Optional[dict] = None,
                      bootstrap: int = 0) -> dict[str, bytes]:
    """All three plots for a leaderboard: {"ratings.png", "win_rates.png", "elo_history.png"} -> PNG bytes.

    Pass ``board`` (from :func:`evalapp.arena.leaderboards.leaderboard`) to reuse it; otherwise one is
    built without bootstrap (the plots show no intervals).
    """
    from .arena.leaderboards import elo_over_time, leaderboard

    if board is None:
        board = leaderboard(db, study=study, group=group, anchor=anchor, bootstrap=bootstrap)
    names, hist, used = elo_over_time(db, study=study, group=group, anchor=anchor,
                                      anchor_value=float(board["anchor"]["rating"]))
    return {"ratings.png": ratings_bar_png(board), "win_rates.png": win_rate_heatmap_png(board),
            "elo_history.png": elo_history_png(names, hist, used, float(board["anchor"]["rating"]))}


RENDERERS = {"ratings": "ratings.png", "winrate": "win_rates.png", "history": "elo_history.png"}


def render(name: str, board: dict, db: Database, study: Optional[str] = None,
           group: Optional[str] = None) -> bytes:
    """One plot by its short name ("ratings" | "winrate" | "history"), for the web's /leaderboard/plots/<name>.png.

    ``board`` is the leaderboard dict already computed for the page (same study/group filters).
    """
    if name == "ratings":
        return ratings_bar_png(board)
    if name == "winrate":
        return win_rate_heatmap_png(board)
    if name == "history":
        from .arena.leaderboards import elo_over_time

        value = float(board["anchor"]["rating"])
        names, hist, used = elo_over_time(db, study=study, group=group, anchor=board["anchor"].get("requested"),
                                          anchor_value=value)
        return elo_history_png(names, hist, used, value)
    raise NotFound(f"unknown plot {name!r}; choose one of {', '.join(RENDERERS)}")


def write_plots(db: Database, out: str | Path, study: Optional[str] = None, group: Optional[str] = None,
                anchor: Optional[str] = "VPT(bc)") -> list[Path]:
    """``evalapp plot --out DIR``: write the three PNG files; returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, data in leaderboard_plots(db, study=study, group=group, anchor=anchor).items():
        p = out / name
        tmp = out / f".{name}.partial"
        tmp.write_bytes(data)
        tmp.replace(p)  # a viewer never sees half a PNG
        paths.append(p)
    return paths
