"""Trust in each annotator: agreement with the consensus of the others (the outlier test of
``evalapp.ratings.outliers``, at :data:`OUTLIER_ALPHA`) and with the other annotators on the pairs of videos they
shared. Figures for the admin's annotator page, the payment export, and the decision to exclude.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..store.judgments import JudgmentRow

__all__ = ["OUTLIER_ALPHA", "MIN_JUDGMENTS", "trust_figures"]

OUTLIER_ALPHA = 0.01  # the test's false-positive rate for an annotator who judges like the others
MIN_JUDGMENTS = 10  # fewer decided judgments than this: not tested


def _finite(x: Any) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def trust_figures(judged: list[JudgmentRow], alpha: float = OUTLIER_ALPHA) -> dict[str, dict[str, Any]]:
    """annotator name -> consensus agreement (observed, expected), the test's p-value, ``outlier`` (flagged), and
    agreement with others on shared video pairs. ``judged``: every judgment of the study, excluded annotators too
    (each annotator is tested against all the others)."""
    from ..ratings.outliers import consensus_outliers, shared_pair_agreement

    rows = [r for r in judged if r.agent_left != r.agent_right]
    names = sorted({r.annotator for r in rows})
    if not rows or len(names) < 2:
        return {}
    agents = sorted({r.agent_a for r in rows} | {r.agent_b for r in rows})
    ai = {n: i for i, n in enumerate(agents)}
    ui = {n: i for i, n in enumerate(names)}
    a = np.array([ai[r.agent_a] for r in rows])
    b = np.array([ai[r.agent_b] for r in rows])
    score = np.array([r.score_a for r in rows])
    who = np.array([ui[r.annotator] for r in rows])
    res = consensus_outliers(a, b, score, who, len(agents), len(names), alpha=alpha, min_judgments=MIN_JUDGMENTS)
    pairs = {frozenset((r.video_left_id, r.video_right_id)) for r in rows}
    pi = {p: i for i, p in enumerate(pairs)}
    item = np.array([pi[frozenset((r.video_left_id, r.video_right_id))] for r in rows])
    # the label is about the pair's two videos: the lower video id won (2), tie (1), the higher won (0)
    low_won = np.array([1 if r.score_a == 0.5 else (2 if (r.outcome == "left") == (r.video_left_id < r.video_right_id)
                                                    else 0) for r in rows])
    shared, shared_agree = shared_pair_agreement(item, low_won, who, len(names))
    return {n: {"consensus_tested": int(res["decided"][u]), "consensus_agreement": _finite(res["agreement"][u]),
                "consensus_expected": _finite(res["expected_agreement"][u]), "outlier_p": _finite(res["p"][u]),
                "outlier": bool(res["flagged"][u]), "shared_pairs": int(shared[u]),
                "shared_agreement": _finite(shared_agree[u])}
            for n, u in ui.items()}
