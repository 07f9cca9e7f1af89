"""Escaping for the export formats, one function per format, used by every writer of that format.

Names (agents, annotators, studies, tasks) are data typed by people: an export must show them as written and
never let them act as a spreadsheet formula, HTML, a Markdown table cell break or TeX. The leaderboard downloads
(:mod:`evalapp.ratings.leaderboard`) and the judgments export (:mod:`evalapp.arena.exports`), on the web and in
the CLI, all go through here.
"""
from __future__ import annotations

import re
import unicodedata
from typing import Union

__all__ = ["csv_cell", "markdown_text", "latex_text", "terminal_text"]

Cell = Union[str, int, float, None]

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
          "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "<": r"\textless{}",
          ">": r"\textgreater{}", "\n": " ", "\r": " "}
_LATEX_RE = re.compile("|".join(re.escape(k) for k in _LATEX))
_MARKDOWN = {"&": "&amp;", "<": "&lt;", ">": "&gt;", "|": "\\|", "\n": " ", "\r": " "}
_MARKDOWN_RE = re.compile("|".join(re.escape(k) for k in _MARKDOWN))


def csv_cell(value: Cell) -> Cell:
    """A CSV cell that a spreadsheet will not run (OWASP's CSV-injection rule): a text cell starting with ``=``,
    ``+``, ``-``, ``@``, tab or CR gets a leading ``'``. Numbers, and text that is a number ("-12.5"), stay as
    they are; None becomes the empty cell."""
    if value is None:
        return ""
    if isinstance(value, str) and value.startswith(_FORMULA_START) and not _NUMBER.fullmatch(value):
        return "'" + value
    return value


def markdown_text(s: str) -> str:
    """``s`` for a Markdown table cell or line: HTML's ``& < >`` as entities, ``|`` escaped, line breaks as spaces."""
    return _MARKDOWN_RE.sub(lambda m: _MARKDOWN[m.group(0)], s)


def latex_text(s: str) -> str:
    """``s`` as LaTeX text (also safe inside a ``%`` comment line): every special character escaped in one pass,
    line breaks as spaces."""
    return _LATEX_RE.sub(lambda m: _LATEX[m.group(0)], s)


def _unprintable(ch: str) -> bool:
    return ch not in "\n\t" and unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Zl", "Zp")


def terminal_text(s: str) -> str:
    """``s`` for a terminal line: control characters (escape sequences, carriage returns), bidirectional controls
    (U+202E turns the rest of a line around) and other invisible format characters as ``\\uXXXX``, so a file or
    study name a message quotes cannot rewrite what the terminal shows. Line breaks and tabs stay."""
    if s.isprintable():
        return s
    return "".join(f"\\u{ord(ch):04x}" if _unprintable(ch) else ch for ch in s)
