"""The one rule for the names people give studies, annotators and agents, and for the whole numbers they type.

Why here (beside :mod:`evalapp.errors`, below every layer): the store registers annotators and agents, the arena
creates studies, the importer and the agent registry name agents; all of them ask this module, so a name that
would break a URL, a file path, a terminal or a table is refused the same way everywhere, and the message says
which character. Names already stored are left as they are: only new ones are checked.
"""
from __future__ import annotations

import re
import unicodedata
from typing import Optional

from .errors import InvalidInput

__all__ = ["BIDI_CONTROLS", "MAX_ID", "name_problem", "check_name", "whole_number", "decimal_number"]

BIDI_CONTROLS = frozenset(chr(c) for c in (*range(0x202A, 0x202F), *range(0x2066, 0x206A), 0x200E, 0x200F, 0x061C))
_DIGITS = re.compile(r"[0-9]+")
_DECIMAL = re.compile(r"[0-9]+(?:\.[0-9]*)?|\.[0-9]+")
# The largest id (or count) every backend's integer column holds: SQLite's INTEGER is 64-bit, PostgreSQL's 32-bit
# (an id past it is a DataError there, not a row that is missing).
MAX_ID = 2**31 - 1


def _describe(ch: str) -> str:
    return f"U+{ord(ch):04X} ({unicodedata.name(ch, 'control character')})"


def name_problem(name: str) -> Optional[str]:
    """Why ``name`` cannot be a name (a sentence naming the character), or None when it can. Checked as typed and
    as NFKC makes it (a full-width solidus is a "/" then)."""
    for text in (name, unicodedata.normalize("NFKC", name)):
        for ch in text:
            if ch in "/\\":
                return f"it contains {ch!r} (a path separator)"
            if ch in BIDI_CONTROLS:
                return f"it contains the bidirectional control {_describe(ch)}"
            category = unicodedata.category(ch)
            if category in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
                return f"it contains the control or unprintable character {_describe(ch)}"
            if category == "Zs" and ch != " ":
                return f"it contains the look-alike space {_describe(ch)}: type an ordinary space"
        if text in (".", ".."):
            return f"{text!r} is a path segment"
    return None


def check_name(kind: str, name: str, error: type[InvalidInput] = InvalidInput) -> str:
    """``name`` in Unicode's NFKC form (so "ｂｏｂ" and "bob", or "ﬁle" and "file", are one name) when it may name a
    ``kind`` ("study", "annotator", "agent"); else ``error`` (400) saying why."""
    problem = name_problem(name)
    if problem is not None:
        raise error(f"a{'n' if kind[:1] in 'aeiou' else ''} {kind} name cannot be {name[:60]!r}: {problem}")
    return unicodedata.normalize("NFKC", name)


def whole_number(raw: object, what: str, lo: int = 0, hi: int = MAX_ID,
                 error: type[InvalidInput] = InvalidInput) -> int:
    """``raw`` (an int, or a str of ASCII digits 0-9 only: not "²" nor "٣") as an int in ``lo..hi``; else ``error``."""
    if isinstance(raw, bool) or not isinstance(raw, (int, str)):
        raise error(f"{what} must be a whole number, got {raw!r}")
    if isinstance(raw, str):
        text = raw.strip()
        if not _DIGITS.fullmatch(text):
            raise error(f"{what} must be a whole number written with the digits 0-9, got {raw[:40]!r}")
        if len(text.lstrip("0")) > 19:  # beyond any database integer: int() of a megabyte of digits is slow, too
            raise error(f"{what} must be between {lo} and {hi}, got a number of {len(text)} digits")
        raw = int(text)
    if not lo <= raw <= hi:
        raise error(f"{what} must be between {lo} and {hi}, got {raw}")
    return raw


def decimal_number(raw: object, what: str, lo: float, hi: float, error: type[InvalidInput] = InvalidInput) -> float:
    """``raw`` (a finite int or float, or a str of ASCII digits with at most one "."; not "٠.٥", "1e3" nor "nan",
    all of which float() takes) as a float in ``lo..hi``; else ``error``."""
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise error(f"{what} must be a number between {lo:g} and {hi:g}, got {raw!r}")
    if isinstance(raw, str):
        text = raw.strip()
        if not _DECIMAL.fullmatch(text) or len(text) > 40:
            raise error(f"{what} must be a number between {lo:g} and {hi:g} written with the digits 0-9 and a "
                        f"point, got {raw[:40]!r}")
        raw = float(text)
    if not lo <= raw <= hi:  # (False for NaN too)
        raise error(f"{what} must be between {lo:g} and {hi:g}, got {raw:g}")
    return float(raw)
