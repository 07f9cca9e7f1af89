"""The leaderboard dict (``leaderboard.build_leaderboard``) as text: table | json | csv | markdown | latex.

A number withheld for too few judgments leaves its cell empty (CSV) or ``-`` (the text formats), and the row's last
column, ``note``, says why ("too few judgments (n = 4): BT intervals, win rate withheld"): number columns hold only
numbers, so a CSV reads into a data frame with numeric columns. The footer (not in the CSV, which is one table)
says how the intervals and the Elo over orders were made and what the minimums are.

LaTeX prints the columns a paper's table needs (:data:`ESSENTIAL`, a row's note as a footnote mark); ``columns``
chooses others (any of :data:`COLUMNS`' keys, for any format).
"""
from __future__ import annotations

import csv
import io
import json

from ..formats.escape import csv_cell, latex_text, markdown_text

__all__ = ["FORMATS", "format_leaderboard", "footer", "COLUMNS", "STYLE_COLUMNS", "ESSENTIAL", "board_columns",
           "row_note", "parse_columns"]

FORMATS = ("table", "json", "csv", "markdown", "latex")

COLUMNS = [("name", "Agent"), ("elo", "Elo"), ("elo_median", "Elo med"), ("elo_low", "Elo lo"),
           ("elo_high", "Elo hi"), ("trueskill_mu", "TS mu"), ("trueskill_sigma", "TS sigma"),
           ("bt", "BT"), ("bt_ci_low", "BT low"), ("bt_ci_high", "BT high"), ("rank_low", "Rank lo"),
           ("rank_high", "Rank hi"), ("games", "Games"), ("wins", "W"), ("losses", "L"), ("ties", "T"),
           ("win_rate", "Win rate")]

STYLE_COLUMNS = [("style_bt", "BT style"), ("style_ci_low", "Style low"), ("style_ci_high", "Style high")]

ESSENTIAL = ("name", "elo", "bt", "bt_ci_low", "bt_ci_high", "games", "win_rate")  # LaTeX's default: one column

# which cells each "too_few" entry of a row stands for, and what the note calls them
WITHHELD = {"bt": ("bt", "style_bt"),
            "intervals": ("elo_low", "elo_high", "bt_ci_low", "bt_ci_high", "rank_low", "rank_high", "style_ci_low",
                          "style_ci_high"),
            "win_rate": ("win_rate",)}
WITHHELD_NAMES = {"bt": "BT", "intervals": "intervals", "win_rate": "win rate"}


def board_columns(board: dict | None) -> list[tuple[str, str]]:
    """The board's columns: the fixed ones, and the style-controlled ones when the board has them."""
    return COLUMNS + (STYLE_COLUMNS if board and board.get("style") else [])


def _cell(v: str | int | float | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.1f}" if abs(v) >= 100 else f"{v:.3f}" if abs(v) < 1.0 else f"{v:.2f}"
    return str(v)


def _row(r: dict, keys: list[str]) -> list[str | int | float | None]:
    """The row's values in column order (None where a number was withheld; :func:`row_note` says why)."""
    return [r[k] for k in keys]


def row_note(r: dict) -> str:
    """Why numbers of the row are missing: ``too few judgments (n = 4): BT, intervals, win rate withheld`` ("")."""
    by_msg: dict[str, list[str]] = {}
    for what, msg in (r.get("too_few") or {}).items():
        if any(r.get(cell) is None for cell in WITHHELD.get(what, ())):
            by_msg.setdefault(msg, []).append(WITHHELD_NAMES.get(what, what))
    return "; ".join(f"{msg}: {', '.join(names)} withheld" for msg, names in by_msg.items())


def parse_columns(text: str | None, fmt: str, board: dict | None = None) -> list[str]:
    """The column keys to print: ``text`` (comma-separated keys, or ``all``), else the format's default;
    the style-controlled columns are there when ``board`` has them (and may always be named)."""
    keys = [k for k, _ in board_columns(board)]
    if not text:
        return list(ESSENTIAL) if fmt == "latex" else keys
    if text.strip().lower() == "all":
        return keys
    chosen = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in chosen if c not in keys + [k for k, _ in STYLE_COLUMNS]]
    if bad:
        from ..suggest import close_matches

        hint = close_matches(bad[0], keys, n=1, cutoff=0.6)
        raise ValueError(f"--columns: {bad[0]!r} is not a column (columns: {', '.join(keys)})."
                         + (f" Did you mean {hint[0]!r}?" if hint else ""))
    return (["name"] if "name" not in chosen else []) + chosen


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


def format_leaderboard(board: dict, fmt: str = "table", columns: list[str] | None = None) -> str:
    """Render ``build_leaderboard``'s dict: "table" (aligned text), "json", "csv", "markdown" or "latex";
    ``columns``: the keys to print (default: every column; LaTeX: :data:`ESSENTIAL`)."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FORMATS)}")
    if fmt == "json":
        return json.dumps(board, indent=2, allow_nan=False)
    rows = board["agents"]
    head_of = dict(COLUMNS + STYLE_COLUMNS)
    keys = [k for k in columns if k in head_of and (k in dict(board_columns(board)))] if columns else \
        parse_columns(None, fmt, board)
    heads = [head_of[k] for k in keys]
    notes = [row_note(r) for r in rows]
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(keys + ["provisional", "note"])
        for r, note in zip(rows, notes):
            w.writerow([csv_cell(v) for v in _row(r, keys)] + ["true" if r.get("provisional") else "false",
                                                                csv_cell(note)])
        return buf.getvalue()
    cells = [[_cell(v) for v in _row(r, keys)] for r in rows]
    foot = footer(board)
    if fmt == "latex":
        marks = sorted(set(n for n in notes if n))
        out = [r"\begin{tabular}{l" + "r" * (len(heads) - 1) + "}", r"\toprule",
               " & ".join(latex_text(h) for h in heads) + r" \\", r"\midrule"]
        for row, note in zip(cells, notes):
            mark = f"$^{{{marks.index(note) + 1}}}$" if note else ""
            out.append(" & ".join([latex_text(row[0]) + mark] + [latex_text(c) for c in row[1:]]) + r" \\")
        out += [r"\bottomrule"]
        out += [r"\multicolumn{%d}{l}{\footnotesize $^{%d}$ %s} \\" % (len(heads), i + 1, latex_text(m))
                for i, m in enumerate(marks)]
        out += [r"\end{tabular}"] + ["% " + latex_text(f) for f in foot]
        return "\n".join(out) + "\n"
    heads, cells = heads + ["Note"], [row + [note] for row, note in zip(cells, notes)]
    if fmt == "markdown":
        out = ["| " + " | ".join(heads) + " |",
               "|" + "|".join("---" if i in (0, len(heads) - 1) else "---:" for i in range(len(heads))) + "|"]
        out += ["| " + " | ".join(markdown_text(c) for c in row) + " |" for row in cells]
        return "\n".join(out + [""] + [f"_{markdown_text(f)}_" for f in foot]) + "\n"
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(heads)]
    last = len(heads) - 1
    line = "  ".join(h.ljust(w) if i in (0, last) else h.rjust(w) for i, (h, w) in enumerate(zip(heads, widths)))
    out = [line.rstrip(), "-" * len(line.rstrip())]
    out += ["  ".join(c.ljust(w) if i in (0, last) else c.rjust(w)
                      for i, (c, w) in enumerate(zip(row, widths))).rstrip() for row in cells]
    return "\n".join(out + [""] + foot) + "\n"

