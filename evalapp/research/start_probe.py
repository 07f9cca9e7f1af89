"""The start probe: can a goal-blind policy tell a group's tasks apart from the first observation alone?

For every task of a group, the first observation of many episodes is taken exactly as the arena's rollouts start
them (``make_env(task, seed=world_seed(base, task, k), start=...)``, the rollout's own seeds): the 128x128 frame
shrunk to 16x16 and the inventory and main-hand item. A linear probe (softmax regression with a small L2 penalty,
features standardised) is trained and tested by k-fold cross-validation; its held-out accuracy, against
chance (1 / the group's tasks), is the figure. With ``start="task"`` (each task's own precondition) the same probe
tells the tasks apart, which shows that it can.

    evalapp evaluate-agents --start-probe --episodes 30
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import cv2
import numpy as np

FRAME = (128, 128)           # the agent's view
SHRUNK = (16, 16)            # what the probe sees of it (INTER_AREA: a mean over 8x8 pixels)
FOLDS = 5
RIDGE = 0.01


def first_observation(task: str, seed: int, start: str) -> dict:
    from ..sim.env import make_env

    obs, _ = make_env(task, seed=seed, render_size=FRAME, start=start).reset()
    return obs


def features(observations: Sequence[dict]) -> np.ndarray:
    """(n, d) float features: the shrunk frame in [0, 1], then log(1 + count) of every item any of the
    observations holds, then a one-hot of the main-hand item."""
    items = sorted({k for o in observations for k, v in o["inventory"].items() if v})
    hands = sorted({o["equipped_items"]["mainhand"]["type"] for o in observations})
    rows = []
    for o in observations:
        frame = cv2.resize(o["pov"], SHRUNK, interpolation=cv2.INTER_AREA).reshape(-1) / 255.0
        inv = np.log1p([float(o["inventory"].get(k, 0)) for k in items])
        hand = np.array([float(o["equipped_items"]["mainhand"]["type"] == h) for h in hands])
        rows.append(np.concatenate([frame, inv, hand]))
    return np.asarray(rows, np.float64)


def _fit_softmax(a: np.ndarray, y: np.ndarray, classes: int, ridge: float) -> np.ndarray:
    """Multinomial logistic regression (the last column of ``a`` is the bias, not penalised) by L-BFGS."""
    from scipy.optimize import minimize

    n, d = a.shape
    onehot = np.eye(classes)[y]
    penal = np.ones((d, 1))
    penal[-1] = 0.0

    def loss(flat: np.ndarray) -> tuple[float, np.ndarray]:
        w = flat.reshape(d, classes)
        z = a @ w
        z -= z.max(1, keepdims=True)
        p = np.exp(z)
        p /= p.sum(1, keepdims=True)
        nll = -np.sum(onehot * np.log(p + 1e-12)) / n
        grad = a.T @ (p - onehot) / n + ridge * penal * w
        return nll + 0.5 * ridge * float(np.sum(penal * w * w)), grad.reshape(-1)

    res = minimize(loss, np.zeros(d * classes), jac=True, method="L-BFGS-B", options={"maxiter": 300})
    return res.x.reshape(d, classes)


def probe_accuracy(x: np.ndarray, y: np.ndarray, folds: int = FOLDS, ridge: float = RIDGE,
                   seed: int = 0) -> float:
    """Held-out accuracy of the linear probe (softmax regression on standardised features, L2 weight ``ridge``)
    by ``folds``-fold cross-validation (folds drawn with ``seed``)."""
    n, classes = len(y), int(y.max()) + 1
    order = np.random.default_rng(seed).permutation(n)
    right = 0
    for f in range(folds):
        test = order[f::folds]
        train = np.setdiff1d(order, test)
        mu, sd = x[train].mean(0), x[train].std(0) + 1e-6
        a = np.hstack([(x[train] - mu) / sd, np.ones((len(train), 1))])
        b = np.hstack([(x[test] - mu) / sd, np.ones((len(test), 1))])
        w = _fit_softmax(a, y[train], classes, ridge)
        right += int(np.sum(np.argmax(b @ w, 1) == y[test]))
    return right / n


def start_probe(groups: Sequence[str] | None = None, episodes: int = 30, base_seed: int = 0, start: str = "group",
                log: Callable[[str], None] | None = None) -> dict:
    """{group: {"tasks", "episodes", "accuracy", "chance", "margin"}}: the probe on the first observations of
    ``episodes`` rollout worlds of each task (seeds ``world_seed(base_seed, task, k)``), from ``start``."""
    from ..agents.seeds import world_seed
    from ..sim.tasks.groups import GROUP_STARTS, group_tasks

    out = {}
    for g in groups or tuple(GROUP_STARTS):
        tasks = group_tasks(g)
        obs, labels = [], []
        for i, t in enumerate(tasks):
            for k in range(episodes):
                obs.append(first_observation(t, world_seed(base_seed, t, k), start))
                labels.append(i)
        acc = probe_accuracy(features(obs), np.asarray(labels))
        chance = 1.0 / len(tasks)
        out[g] = {"tasks": list(tasks), "episodes": episodes, "accuracy": round(acc, 3), "chance": round(chance, 3),
                  "margin": round(acc - chance, 3)}
        if log is not None:
            log(f"start probe {g} ({start} starts, {len(obs)} episodes): accuracy {acc:.3f}, chance {chance:.3f}")
    return out
