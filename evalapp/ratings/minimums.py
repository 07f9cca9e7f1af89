"""The least data each estimate on a leaderboard needs before a number is shown in its place.

Below a minimum the leaderboard (page, ``evalapp leaderboard``, ``evalapp ratings``, every download) says
``too few judgments (n = ...)`` instead of the number. The minimums, and why (measured with ``bt_with_intervals``,
200 bootstrap rounds, 200-300 synthetic data sets per size:
``OMP_NUM_THREADS=1 pytest tests/ratings/test_ratings_minimums.py -m slow -s``):

- **Position effect: 30 judgments with a left/right record.** With no true left advantage (4 agents), the 95%
  interval held 0 in 74% of data sets at 3 judgments, 88.5% at 10, 90% at 20, 95% at 30 and 94.5% at 50; the
  90th percentile of |estimate| was 897, 1243, 616, 186 and 124 Elo. Below 30 the estimate is often the ridge's
  limit (three judgments gave "1034.7 Elo [413.4, 1065.2]"), so below 30 the position term is also left out of
  the BT fit.
- **An agent's BT rating and its intervals (BT interval, rank interval, range of Elo over orders): 10 judgments
  of that agent** (the anchor's BT is its value by definition and always shown). A resample of an even agent's
  n games is all wins or all losses with probability 2 * 0.5^n: 6% at n = 5, more than the 2.5% in a tail, so
  the interval's ends are where the ridge stops a separated fit; at 10 it is 0.2%. Measured for an agent with n
  games among well-measured others: the anchored interval held the anchored truth in 82% at 2 games, 89% at 5,
  94% at 10 and 95% at 20, with median widths 1311, 1973, 672 and 384 Elo.
- **A win rate: 5 games (of the pair in a win-rate matrix, of the agent in its row).** Below 5 one more judgment
  moves the rate by more than 20 points; this one is a reading rule, not a measurement.
"""
from __future__ import annotations

__all__ = ["MIN_POSITION_JUDGMENTS", "MIN_AGENT_JUDGMENTS", "MIN_WIN_RATE_GAMES", "too_few", "enough",
           "minimums", "minimums_note", "PROVISIONAL_JUDGMENTS", "PROVISIONAL_WIDTH", "provisional",
           "provisional_note"]

MIN_POSITION_JUDGMENTS = 30
MIN_AGENT_JUDGMENTS = 10
MIN_WIN_RATE_GAMES = 5
# The stability rule: an agent is provisional until it has >= PROVISIONAL_JUDGMENTS judgments and its anchored 95% BT
# interval is narrower than PROVISIONAL_WIDTH Elo points; chosen with `evalapp simulate` (docs/ratings.md, "The
# stability rule").
PROVISIONAL_JUDGMENTS = 30
PROVISIONAL_WIDTH = 150.0


def too_few(n: int) -> str:
    """What is shown instead of a number: ``too few judgments (n = 3)``."""
    return f"too few judgments (n = {int(n)})"


def enough(n: int, minimum: int) -> bool:
    """True when ``n`` judgments reach ``minimum``."""
    return int(n) >= int(minimum)


def minimums() -> dict[str, int]:
    """The minimums, JSON-ready (a leaderboard carries them so that a download says what it withheld)."""
    return {"position_effect": MIN_POSITION_JUDGMENTS, "agent_intervals": MIN_AGENT_JUDGMENTS,
            "win_rate": MIN_WIN_RATE_GAMES}


def minimums_note() -> str:
    """One line for the leaderboard's footer."""
    return (f"Too few judgments: an agent's BT and intervals need >= {MIN_AGENT_JUDGMENTS} judgments of it, a win rate "
            f">= {MIN_WIN_RATE_GAMES} games, the position effect >= {MIN_POSITION_JUDGMENTS} judgments with sides")


def provisional(games: int, ci_low: float | None, ci_high: float | None, is_anchor: bool = False,
                judgments: int = PROVISIONAL_JUDGMENTS, width: float = PROVISIONAL_WIDTH) -> bool:
    """True while an agent's rating is provisional: fewer than ``judgments`` judgments, or a BT interval (of the gap
    to the anchor) no narrower than ``width`` Elo, or none. The anchor's interval is its value by definition, so
    only the count applies to it."""
    if int(games) < int(judgments):
        return True
    if is_anchor:
        return False
    if ci_low is None or ci_high is None:
        return True
    return not (float(ci_high) - float(ci_low) < float(width))


def provisional_note() -> str:
    """The footer line that explains the marker."""
    return (f"Provisional (fewer than {PROVISIONAL_JUDGMENTS} judgments, or a BT interval {PROVISIONAL_WIDTH:g} Elo "
            "wide or wider)")
