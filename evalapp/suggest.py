"""The one "did you mean" of evalapp (difflib, as lm-evaluation-harness does for task names)."""
from __future__ import annotations

import difflib
from collections.abc import Iterable


def close_matches(word: object, options: Iterable[str], n: int = 3, cutoff: float = 0.5) -> list[str]:
    """Up to ``n`` known names close to ``word``, best first, case aside (``grot`` finds ``GROOT``: names such as
    agents' are written in capitals, and people type them in lower case)."""
    names = list(dict.fromkeys(str(o) for o in options))
    by_folded: dict[str, str] = {}
    for name in names:
        by_folded.setdefault(name.casefold(), name)
    found = difflib.get_close_matches(str(word).casefold(), list(by_folded), n=n, cutoff=cutoff)
    return [by_folded[f] for f in found]


def did_you_mean(word: object, options: Iterable[str], n: int = 1, cutoff: float = 0.5) -> str:
    """``"; did you mean 'x'?"`` (or ``'x', 'y'`` for several), or ``""`` when nothing is close: append to a message."""
    close = close_matches(word, options, n=n, cutoff=cutoff)
    return f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
