"""The one "did you mean" of evalapp (difflib, as lm-evaluation-harness does for task names)."""
from __future__ import annotations

import difflib
from collections.abc import Iterable


def close_matches(word: object, options: Iterable[str], n: int = 3, cutoff: float = 0.5) -> list[str]:
    """Up to ``n`` known names close to ``word``, best first."""
    return difflib.get_close_matches(str(word), [str(o) for o in options], n=n, cutoff=cutoff)


def did_you_mean(word: object, options: Iterable[str], n: int = 1, cutoff: float = 0.5) -> str:
    """``"; did you mean 'x'?"`` (or ``'x', 'y'`` for several), or ``""`` when nothing is close: append to a message."""
    close = close_matches(word, options, n=n, cutoff=cutoff)
    return f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
