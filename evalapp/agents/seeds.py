"""Every world seed an episode is played in, one helper per job, each in its own namespace of :func:`stable_int`.

- :func:`world_seed`: episode k of a task in the rollouts (the same for every agent, so two videos of a judged pair
  can show the same world), in human play, in evaluate-agents' groups regime and in weights_eval's check;
  :func:`evaluation_seed`: the shared-start evaluation's worlds (``world_seed`` in the shared start's name).
- :func:`reference_seed`, :func:`task_reference_seed`, :func:`shared_start_reference_seed` and :data:`BIAS_SEED`:
  the worlds of reference videos, which no evaluation or training episode uses.
- :func:`dataset_seed`: the worlds of GROOT's training episodes, offset past :data:`SEED_OFFSET` and checked against
  every seed above (:func:`eval_seeds`), so no evaluation world is ever trained on.
"""
from __future__ import annotations

import hashlib
from functools import lru_cache

SEED_OFFSET = 10_000          # dataset world seeds are >= this ...
EVAL_BASE_SEEDS = range(10)   # ... and never equal an evaluation seed of these base seeds
EVAL_EPISODES = 1000          # ... for episodes 0..999
SHARED = "shared-start"       # the namespace of shared-start worlds (one seed per episode index, all tasks)


def stable_int(*parts) -> int:
    """A 31-bit integer from ``parts`` that is the same on every machine and Python run (no hash())."""
    h = hashlib.blake2b(":".join(str(p) for p in parts).encode(), digest_size=8).digest()
    return int.from_bytes(h, "little") & 0x7FFFFFFF


def world_seed(base_seed: int, task: str, episode: int) -> int:
    """The world seed of episode ``episode`` of ``task``: the same for every agent, stable across machines."""
    return stable_int("world", base_seed, task, episode)


def evaluation_seed(base_seed: int, episode: int) -> int:
    """World seed of evaluation episode ``episode``: the rollouts' ``world_seed`` in the shared start's name."""
    return world_seed(base_seed, SHARED, episode)


def reference_seed(task: str) -> int:
    """A seed no evaluation episode uses (its own namespace)."""
    return stable_int("reference", task)


BIAS_SEED = stable_int("reference", "bias")  # the free-travel bias video's world


def task_reference_seed(task: str, index: int) -> int:
    """The world seed of the ``index``-th of several references of ``task`` from its own start (evaluate-agents'
    groups regime): the reference namespace, so no evaluation or training episode uses it."""
    return stable_int("reference", task, index)


def shared_start_reference_seed(task: str, index: int) -> int:
    """The world seed of reference ``index`` of ``task`` from the shared start: the reference namespace, so no
    evaluation or training episode uses it."""
    return stable_int("reference", "shared-start", task, index)


@lru_cache(maxsize=1)
def eval_seeds() -> frozenset:
    """Every world seed the rollout (and the reference videos) could use for the default base seeds."""
    from ..sim.tasks import SIM_TASK_IDS
    from ..sim.tasks.shared import SHARED_START_TASKS

    # the rollouts' worlds (per task) and the evaluation's shared-start worlds (evaluation_seed)
    seeds = {world_seed(b, t, k) for b in EVAL_BASE_SEEDS for t in (*SIM_TASK_IDS, SHARED)
             for k in range(EVAL_EPISODES)}
    seeds |= {reference_seed(t) for t in SIM_TASK_IDS} | {BIAS_SEED}
    seeds |= {shared_start_reference_seed(t, k) for t in SHARED_START_TASKS for k in range(EVAL_EPISODES)}
    seeds |= {task_reference_seed(t, k) for t in SIM_TASK_IDS for k in range(EVAL_EPISODES)}
    return frozenset(seeds)


def dataset_seed(base_seed: int, name: str, episode: int) -> int:
    """World seed of training episode ``episode`` of ``name`` (a task id, "travel" or "random"): its own
    hash namespace offset past SEED_OFFSET, re-drawn in the (astronomically rare) case it hits an eval seed."""
    taken = eval_seeds()
    salt = 0
    while True:
        s = SEED_OFFSET + stable_int("dataset", base_seed, name, episode, salt) % (2**31 - 1 - SEED_OFFSET)
        if s not in taken:
            return s
        salt += 1
