"""The leaderboard dict (``leaderboard.build_leaderboard``) as text: table | json | csv | markdown | latex.

A number withheld for too few judgments is printed as "too few judgments (n = ...)" in its cell (in the CSV too:
a reader sees why the cell has no number); the footer (not in the CSV, which is one table) says how the intervals
and the Elo over orders were made and what the minimums are.
"""
from __future__ import annotations

import csv
import io
import json

from ..escape import csv_cell, latex_text, markdown_text

__all__ = ["FORMATS", "format_leaderboard", "footer", "COLUMNS", "STYLE_COLUMNS", "columns"]

FORMATS = ("table", "json", "csv", "markdown", "latex")

COLUMNS = [("name", "Agent"), ("elo", "Elo"), ("elo_median", "Elo med"), ("elo_low", "Elo lo"),
           ("elo_high", "Elo hi"), ("trueskill_mu", "TS mu"), ("trueskill_sigma", "TS sigma"),
           ("bt", "BT"), ("bt_ci_low", "BT low"), ("bt_ci_high", "BT high"), ("rank_low", "Rank lo"),
           ("rank_high", "Rank hi"), ("games", "Games"), ("wins", "W"), ("losses", "L"), ("ties", "T"),
           ("win_rate", "Win rate")]

STYLE_COLUMNS = [("style_bt", "BT style"), ("style_ci_low", "Style low"), ("style_ci_high", "Style high")]

# which cells each "too_few" entry of a row stands for
WITHHELD = {"bt": ("bt", "style_bt"),
            "intervals": ("elo_low", "elo_high", "bt_ci_low", "bt_ci_high", "rank_low", "rank_high", "style_ci_low",
                          "style_ci_high"),
            "win_rate": ("win_rate",)}


def columns(board: dict) -> list[tuple[str, str]]:
    """The board's columns: the fixed ones, and the style-controlled ones when the board has them."""
    return COLUMNS + (STYLE_COLUMNS if board.get("style") else [])


def _cell(v: str | int | float | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.1f}" if abs(v) >= 100 else f"{v:.3f}" if abs(v) < 1.0 else f"{v:.2f}"
    return str(v)


def _row(r: dict, keys: list[str]) -> list[str | int | float | None]:
    """The row's values in column order, with the too-few message where a number was withheld."""
    why = {cell: msg for what, msg in (r.get("too_few") or {}).items() for cell in WITHHELD.get(what, ())}
    return [why[k] if r[k] is None and k in why else r[k] for k in keys]


def footer(board: dict) -> list[str]:
    """The lines under the table: anchor, settled, how intervals and Elo over orders were made, minimums,
    position effect."""
    anchor = board["anchor"]
    out = [f"Anchor: {anchor['agent']} = {anchor['rating']:g}" + (f" ({anchor['note']})" if anchor.get("note") else ""),
           f"Ranking settled (adjacent BT intervals disjoint): {'yes' if board['settled'] else 'no'}"]
    notes = board.get("notes") or {}
    out += [notes[k] for k in ("intervals", "elo_orders", "minimums") if notes.get(k)]
    shaky = [r["name"] for r in board.get("agents", []) if r.get("provisional")]
    if notes.get("provisional"):
        out.append(f"{notes['provisional']}: {', '.join(shaky) if shaky else 'none'}")
    out += [notes[k] for k in ("robustness", "style") if notes.get(k)]
    pe = board.get("position_effect")
    if pe:
        text = pe["too_few"] or f"{_cell(pe['elo'])} Elo [{_cell(pe['ci_low'])}, {_cell(pe['ci_high'])}]"
        out.append(f"Position effect (left advantage): {text}")
    if board.get("ties") == "davidson":
        nu = board.get("nu")
        ci = f" [{_cell(board['nu_ci_low'])}, {_cell(board['nu_ci_high'])}]" if board.get("nu_ci_low") is not None else ""
        out.append("Ties: Davidson model (BT columns), nu = " + (f"{_cell(nu)}{ci}" if nu is not None else "-")
                   + " (tie odds of two equal agents)")
    return out


def format_leaderboard(board: dict, fmt: str = "table") -> str:
    """Render ``build_leaderboard``'s dict: "table" (aligned text), "json", "csv", "markdown" or "latex"."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if fmt == "json":
        return json.dumps(board, indent=2, allow_nan=False)
    rows = board["agents"]
    keys = [k for k, _ in columns(board)]
    heads = [h for _, h in columns(board)]
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(keys + ["provisional"])
        for r in rows:
            w.writerow([csv_cell(v) for v in _row(r, keys)] + ["true" if r.get("provisional") else "false"])
        return buf.getvalue()
    cells = [[_cell(v) for v in _row(r, keys)] for r in rows]
    foot = footer(board)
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
