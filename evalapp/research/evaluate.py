"""Does an agent follow its reference video? Measured in the arena's own starts, or in the 10-task shared start
the shipped weights were trained in.

Regime ``groups`` (the default: all 30 tasks): every episode starts from its task's group start
(``evalapp/sim/tasks/groups.py``), made by the same ``make_env(task, seed, start="group")`` the rollouts use, in the
rollouts' own worlds (``world_seed(base_seed, task, k)``, which ``evalapp dataset`` never trains on); references
are each task's scripted expert in its own start (another biome: ``references.make_task_reference``, reference
worlds ``task_reference_seed``). A group's tasks share their start, so an episode in a world of column task c is
scored on every rubric of c's group, and the goal-following matrix is one matrix per group: cell [r][c] = the mean
level on c's rubric given r's reference in c's worlds. The claims count columns over all groups.

Regime ``shared-start`` (what the shipped weights' claims were measured in): every episode is played in a
shared-start world (``evalapp/sim/tasks/shared.py``: one spawn, biome, inventory and
set of animals from which all ``SHARED_START_TASKS`` can be done), so the world does not tell the task: only the
reference video can. Worlds are ``evaluation_seed(base_seed, k)``, which ``evalapp dataset`` never trains on
(``agents.seeds.eval_seeds`` holds them); references are the shared-start experts in their own seed namespace
(``references.make_shared_start_reference``). Because every task starts from the same state, one episode is scored
on every task's rubric at once (a scorer per task, each fed the same steps), so one trajectory per (reference,
world) fills a whole row of the matrix.

  goal_following   rows = the task whose reference the agent is given, columns = the task whose rubric is scored,
                   cells = mean level over the worlds; claim: the diagonal is its column's largest cell (strictly)
                   on >= 75 % of the tasks (issue 13: 6 of 8)
  tournament       GROOT, STEVE-1(visual), VPT(bc), scripted, random on the same (task, world) pairs (the agent is
                   given the task's reference), higher level wins, equal ties: win rates (and their
                   wins / ties / losses, ``head_to_head``) and Elo with VPT(bc) = 1500
                   (``programmatic.level_leaderboard``); claim: GROOT wins >= 70 % against VPT(bc)
  level_fraction   per agent: the level on the task asked for as a share of its top rung, per task, per group and
                   the mean over tasks; claim (groups regime, issue 31): GROOT's mean >= 0.45
  lambda_sweep     GROOT's mean level over the tasks for lambda in SWEEP; claim: the best lambda > 0 beats lambda = 0
  goal_space       the goal embeddings of every reference, projected by PCA, and a leave-one-out nearest-centroid
                   task accuracy (chance = 1 / tasks)
  composition      GROOT given reference a's last 64 active frames followed by b's, and the levels on a and b
  tool_choice      per agent and task: the fraction of steps at which the selected hotbar slot holds the task's
                   tool (``tool_slot``), the one choice the shared start leaves to the goal alone
  goal_tv          per groot-kind agent: the mean total variation between its button distributions under two
                   tasks' references over ``tv_steps`` steps of one world (VPT(bc): exactly 0 by construction)

``evalapp evaluate-agents`` (``evalapp/cli/research.py``) is the command; ``evaluate_plots`` draws the figures.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence

import numpy as np

from ..agents.episodes import Step, run_episodes
from ..agents.policies import groot_agent
from ..agents.registry import make_policy
from ..agents.references import SEARCH_STEPS, make_bias, make_shared_start_reference, make_task_reference
from ..agents.registry import PAPER_AGENTS, AgentSpec, builtin_spec
from ..agents.seeds import evaluation_seed, stable_int, world_seed
from ..agents.filming import EpisodeSpec
from ..rollout.runner import RolloutError
from .episode_cache import EpisodeCache

if TYPE_CHECKING:
    from groot.agent import GrootAgent

    from ..sim.env import SimEnv

SWEEP = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0)  # the paper's condition-scale figure
AGENTS = PAPER_AGENTS  # evaluated by default
ANCHOR = "VPT(bc)"
FAST = (128, 128)  # the small preset's input = the env's fast path
COMPOSE_HALF = 64  # frames of each reference in a composed one (GROOT reads the first 128)
WIN_RATE_CLAIM, DIAGONAL_CLAIM = 0.70, 0.75
GROUP_DIAGONAL_CLAIM = 2 / 3    # issue 31: the diagonal best in >= 20 of the 30 columns
LEVEL_FRACTION_CLAIM = 0.45     # issue 31: GROOT's mean level >= this share of the top rung (groups regime)
REGIMES = ("groups", "shared-start")


@dataclass(frozen=True)
class Settings:
    tasks: tuple[str, ...]
    episodes: int = 10              # worlds per task (the claims: 10)
    steps: int = 300                # steps per episode (15 s of game time)
    base_seed: int = 0
    refs_per_task: int = 10         # reference videos per task; episode k is given reference k mod this
    ref_steps: int = SEARCH_STEPS   # the most steps an expert gets to show its task in a reference
    lambdas: tuple[float, ...] = SWEEP
    compose: tuple[tuple[str, str], ...] = ()  # task pairs (default: consecutive pairs of ``tasks``)
    tv_steps: int = 100             # steps of the goal-TV measurement (issue 13's fast test: 100)
    regime: str = "groups"          # groups: the arena's group starts; shared-start: issue 13's
    # the agents whose whole goal-following matrix is played (None: every groot-kind one); the others play the
    # diagonal only (their task's own reference), which is all the tournament reads: a third of a held-out run
    matrix_agents: Optional[tuple[str, ...]] = None

    def __post_init__(self) -> None:
        from ..sim.tasks import SIM_TASK_IDS
        from ..sim.tasks.shared import SHARED_START_TASKS

        if self.regime not in REGIMES:
            raise RolloutError(f"unknown regime {self.regime!r}; regimes: {', '.join(REGIMES)}")
        known = SHARED_START_TASKS if self.regime == "shared-start" else SIM_TASK_IDS
        bad = [t for t in self.tasks if t not in known]
        if bad or not self.tasks:
            raise RolloutError(f"tasks {', '.join(bad) or '(none)'}: the {self.regime} evaluation plays "
                               f"{'shared-start tasks' if self.regime == 'shared-start' else 'tasks'} "
                               f"({', '.join(known)})")
        if min(self.episodes, self.steps, self.refs_per_task, self.ref_steps, self.tv_steps) < 1:
            raise RolloutError("episodes, steps, refs-per-task, ref-steps and tv-steps must each be at least 1")
        if any(a not in self.tasks or b not in self.tasks or a == b or b not in self.mates(a) for a, b in self.compose):
            raise RolloutError("each composed pair must be two different tasks of --tasks (of one group)")

    def plays_matrix(self, agent: str) -> bool:
        return self.matrix_agents is None or agent in self.matrix_agents

    def mates(self, task: str) -> tuple[str, ...]:
        """The evaluated tasks whose rubrics an episode of ``task`` is scored on: those that share its start."""
        if self.regime == "shared-start":
            return self.tasks
        from ..sim.tasks import SPECS

        return tuple(t for t in self.tasks if SPECS[t].group == SPECS[task].group)

    def start_of(self, task: str) -> str:
        """The name of the start ``task`` is played from: its group's, or "shared-start"."""
        if self.regime == "shared-start":
            return "shared-start"
        from ..sim.tasks import SPECS

        return SPECS[task].group

    def groups(self) -> list[tuple[str, ...]]:
        """The evaluated tasks by shared start, in order (one group in the shared-start regime)."""
        out: list[tuple[str, ...]] = []
        for t in self.tasks:
            if not any(t in g for g in out):
                out.append(self.mates(t))
        return out

    def worlds(self, task: str) -> list[int]:
        """World seeds of ``task``'s episodes: the rollouts' own (groups) or the shared-start evaluation's."""
        if self.regime == "shared-start":
            return [evaluation_seed(self.base_seed, k) for k in range(self.episodes)]
        return [world_seed(self.base_seed, task, k) for k in range(self.episodes)]

    def make_env(self, task: str, seed: int, steps: int) -> SimEnv:
        """The episode's env, as the rollouts make it (groups) or from the shared start."""
        from ..sim.env import SimEnv, make_env
        from ..sim.tasks.shared import shared_start_task

        if self.regime == "shared-start":
            return SimEnv(shared_start_task(task), seed=seed, render_size=FAST, max_steps=steps)
        from ..agents.filming import ARENA_START

        return make_env(task, seed=seed, render_size=FAST, max_steps=steps, start=ARENA_START)

    def pairs(self) -> tuple[tuple[str, str], ...]:
        return self.compose or tuple(p for g in self.groups() for p in zip(g[0:-1:2], g[1::2]))


@dataclass
class Run:
    """One episode: the agent is asked to do ``task`` (its reference, or the scripted expert's task) in world
    ``seed``; ``levels`` = the level reached on every evaluated task's rubric."""

    task: str
    seed: int
    episode: int
    reference: Optional[np.ndarray] = None
    ref: str = ""   # which reference: "<task>/<index>" (a composed one "<a>+<b>/<index>"), for the episode cache
    levels: dict = field(default_factory=dict)
    slots: list = field(default_factory=list)  # the selected hotbar slot after each step


# ---------------------------------------------------------------------------------------------- playing
def shared_references(tasks: Sequence[str], n: int, ref_steps: int = SEARCH_STEPS,
                      cache: Optional[Path] = None, regime: str = "shared-start") -> dict[str, list[np.ndarray]]:
    """``n`` reference videos per task at 128x128 (reference worlds 0..n-1), cached in an .npz when ``cache``: from
    the shared start, or (regime groups) from each task's own start, in another biome than its group start."""
    stored = dict(np.load(cache)) if cache is not None and cache.is_file() else {}
    refs, made = {}, False
    for t in tasks:
        refs[t] = []
        for i in range(n):
            key = f"{t}/{i}/{ref_steps}" if regime == "shared-start" else f"own/{t}/{i}"
            if key not in stored:
                stored[key] = (make_shared_start_reference(t, i, FAST, ref_steps)[0] if regime == "shared-start"
                               else make_task_reference(t, FAST, index=i, search_steps=ref_steps)[0])
                made = True
            refs[t].append(stored[key])
    if made and cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        np.savez(cache.with_suffix(".tmp.npz"), **stored)
        cache.with_suffix(".tmp.npz").replace(cache)
    return refs


def play(spec: AgentSpec, runs: Sequence[Run], s: Settings, bias: Optional[np.ndarray] = None,
         cond_scale: Optional[float] = None, cache: Optional[EpisodeCache] = None) -> None:
    """Play ``runs`` (batches of the agent's batch size) and fill each run's ``levels`` for every task its episode
    shares a start with (``s.mates``). ``cond_scale`` overrides a groot-kind agent's own (0: no bias video).
    ``cache``: episodes already played are taken from it, and each batch is written to it as it ends."""
    keys = [_episode_key(spec, r, s, cond_scale, cache) for r in runs] if cache is not None else [None] * len(runs)
    todo = []
    for r, key in zip(runs, keys):
        done = cache.get(key) if cache is not None else None
        if done is None:
            todo.append((r, key))
        else:
            r.levels, r.slots = dict(done["levels"]), list(done["slots"])
    batch = spec.batch if spec.kind == "groot" else len(todo)
    for i in range(0, len(todo), max(1, batch)):
        part = todo[i:i + batch]
        _play_batch(spec, [r for r, _ in part], s, bias, cond_scale)
        if cache is not None:
            for r, key in part:
                cache.put(key, {"levels": r.levels, "slots": r.slots})


def _episode_key(spec: AgentSpec, r: Run, s: Settings, cond_scale: Optional[float], cache: EpisodeCache) -> str:
    lam = None if spec.kind != "groot" else float(spec.settings["cond_scale"] if cond_scale is None else cond_scale)
    return cache.key(spec, {"regime": s.regime, "steps": s.steps, "ref_steps": s.ref_steps, "task": r.task,
                            "seed": r.seed, "episode": r.episode, "reference": r.ref, "cond_scale": lam,
                            "scored": sorted(s.mates(r.task))})  # sorted: the key is the same whatever --tasks' order


def _play_batch(spec: AgentSpec, runs: Sequence[Run], s: Settings, bias: Optional[np.ndarray],
                cond_scale: Optional[float]) -> None:
    from ..sim.tasks import TASKS

    steps = s.steps
    envs = [s.make_env(r.task, r.seed, steps) for r in runs]
    started = [env.reset() for env in envs]
    obs, infos = [o for o, _ in started], [i for _, i in started]
    # the scorers of every task sharing the start ride along: the world is the same whatever the task
    scorers = [{t: TASKS[t].new_scorer() for t in s.mates(r.task)} for r in runs]
    episodes = [EpisodeSpec(spec.name, r.task, r.episode, r.seed, steps) for r in runs]
    if spec.kind == "groot":
        agent = groot_agent(spec)
        lam = float(spec.settings["cond_scale"] if cond_scale is None else cond_scale)
        # one sampler per episode, seeded by its world only: the same noise whatever the reference, lambda or batch
        # (common random numbers), so that differences between rows or lambdas come from the goal alone
        seed = [stable_int("evaluate", spec.name, r.seed, r.episode) for r in runs]
        if agent.conditioned:
            agent.reset([r.reference for r in runs], bias_video=bias if lam > 0 else None,
                        cond_scale=lam if lam > 0 else None, seed=seed)
        else:
            agent.reset(None, batch_size=len(runs), seed=seed)

        def act(t: int, obs: list, _infos: list) -> list[dict]:
            return agent.act([{"pov": o["pov"]} for o in obs])
    else:
        policy = make_policy(spec)
        policy.reset(envs, episodes)

        def act(t: int, obs: list, _infos: list) -> list[dict]:
            return policy.act(obs, envs)

    def after(step: Step) -> bool:
        env = envs[step.i]
        for s in scorers[step.i].values():
            s.update(env, env.events)
        runs[step.i].slots.append(int(env.player.inventory.selected))
        return False

    run_episodes(envs, act, steps, obs, infos, after)
    for r, sc in zip(runs, scorers):
        r.levels = {t: int(s.level) for t, s in sc.items()}


# ---------------------------------------------------------------------------------------------- measuring
def goal_runs(spec: AgentSpec, s: Settings, refs: dict, bias: np.ndarray, cond_scale: Optional[float] = None,
              cache: Optional[EpisodeCache] = None, own_only: bool = False) -> dict[tuple[str, str, int], Run]:
    """{(reference task r, column task c, k): the episode given r's reference in c's k-th world}, for r sharing c's
    start; every such task scored. In the shared start every column has the same worlds, so (r, c, k) is one
    episode for all c. An agent that cannot see the reference (VPT(bc)) plays each world once and that episode
    stands for every row; scripted and random agents play each world with its column's task. ``own_only``: only
    the diagonal (r = c), what the condition-scale sweep reads."""
    conditioned = spec.kind == "groot" and groot_agent(spec).conditioned
    played: dict[tuple[str, int], Run] = {}
    keys: dict[tuple[str, str, int], tuple[str, int]] = {}
    for c in s.tasks:
        for k, seed in enumerate(s.worlds(c)):
            for r in ((c,) if own_only else s.mates(c)):
                # a goal-blind groot plays each world once, filed under the group's first task by name (not by
                # --tasks' order, so that the episode cache finds it under any order)
                who = r if conditioned else c if spec.kind != "groot" else min(s.mates(c))
                if (who, seed) not in played:
                    played[(who, seed)] = Run(who, seed, k, refs[who][k % s.refs_per_task] if conditioned else None,
                                              f"{who}/{k % s.refs_per_task}" if conditioned else "")
                keys[(r, c, k)] = (who, seed)
    # batched by reference task, then world: the shared-start regime's batches stay those its figures came from
    todo = sorted(played.values(), key=lambda run: (s.tasks.index(run.task), run.episode, run.seed))
    play(spec, todo, s, bias, cond_scale, cache)
    return {key: played[v] for key, v in keys.items()}


def goal_following(spec: AgentSpec, s: Settings, refs: dict, bias: np.ndarray, cond_scale: Optional[float] = None,
                   cache: Optional[EpisodeCache] = None, own_only: bool = False) -> dict[tuple[str, str, int], dict]:
    """Levels on every task sharing the start, of one episode per (reference r, column c, world k) (``goal_runs``)."""
    return {key: run.levels for key, run in goal_runs(spec, s, refs, bias, cond_scale, cache, own_only).items()}


def own_levels(levels: dict, s: Settings) -> dict[tuple[str, int], int]:
    """{(task, k): the level on ``task`` when asked to do it in its k-th world} (the tournament's and the sweep's)."""
    return {(t, k): levels[(t, t, k)][t] for t in s.tasks for k in range(s.episodes)}


def level_fraction(own: dict[tuple[str, int], int], s: Settings) -> dict:
    """The level reached on the task asked for as a share of its top rung: per task (over its worlds), per group and
    the mean over tasks (each task counts once, whatever its number of rungs)."""
    from ..sim.tasks import TASKS

    per_task = {t: round(float(np.mean([own[(t, k)] for k in range(s.episodes)]) / TASKS[t].max_level), 3)
                for t in s.tasks}
    groups: dict[str, list[float]] = {}
    for t, v in per_task.items():
        groups.setdefault(s.start_of(t), []).append(v)
    return {"mean": round(float(np.mean(list(per_task.values()))), 3),
            "by_group": {g: round(float(np.mean(v)), 3) for g, v in groups.items()}, "per_task": per_task}


def tool_choice(runs: dict[tuple[str, str, int], Run], s: Settings) -> dict:
    """Per task asked for: the mean fraction of steps holding its tool; ``tool_tasks`` = the mean over the tasks
    whose tool is not in the slot the episode starts with (there the agent must press the right key)."""
    from ..sim.tasks.groups import group_start_task
    from ..sim.tasks.shared import shared_start_task, start_tool_slot

    start = shared_start_task if s.regime == "shared-start" else group_start_task
    slot = {t: start_tool_slot(start(t)) for t in s.tasks}
    per_task = {t: round(float(np.mean([np.mean(np.asarray(runs[(t, t, k)].slots) == slot[t])
                                        for k in range(s.episodes)])), 3) for t in s.tasks}
    tools = [v for t, v in per_task.items() if slot[t] != 0]     # every start selects slot 0
    return {"per_task": per_task, "tool_tasks": round(float(np.mean(tools)), 3) if tools else None}


def matrix(levels: dict, s: Settings, tasks: Sequence[str]) -> list[list[float]]:
    """cells[r][c] = mean level on task c given task r's reference, in c's worlds (``tasks`` share a start)."""
    return [[round(float(np.mean([levels[(r, c, k)][c] for k in range(s.episodes)])), 3) for c in tasks]
            for r in tasks]


def diagonal_best(cells: list[list[float]]) -> list[bool]:
    """Per column: is the diagonal cell strictly larger than every other cell of its column (a column of equal
    cells shows no following)."""
    m = np.asarray(cells, dtype=float)
    return [bool(all(m[c, c] > m[r, c] for r in range(len(m)) if r != c)) for c in range(len(m))]


def goal_matrices(levels: dict, s: Settings) -> dict:
    """The goal-following matrix of each start's tasks; ``diagonal_best`` lists every column's, in task order. The
    shared-start regime has one matrix (rows, cols and cells at the top level, as its evaluation files have them)."""
    mats = {}
    for g in s.groups():
        cells = matrix(levels, s, g)
        mats[g[0]] = {"rows": list(g), "cols": list(g), "cells": cells, "diagonal_best": diagonal_best(cells)}
    best = {t: m["diagonal_best"][i] for m in mats.values() for i, t in enumerate(m["cols"])}
    if s.regime == "shared-start":
        return next(iter(mats.values()))
    return {"groups": {s.start_of(first): m for first, m in mats.items()},
            "diagonal_best": [best[t] for t in s.tasks]}


def tournament(diag: dict[str, dict], s: Settings, anchor: str = ANCHOR) -> dict:
    """Level pairs of the agents on the same (task, world): win rates and the leaderboard (Elo anchored at
    ``anchor`` = 1500). ``diag[agent][(task, k)]`` = the agent's level on ``task`` when asked to do it."""
    from ..arena.programmatic import level_leaderboard, level_pairs

    names = sorted(diag)
    rows = []  # shaped like store.rollouts.level_videos: (id, agent, task, world seed, level, task group)
    for name in names:
        for (t, k), lv in sorted(diag[name].items()):
            group = s.start_of(t)
            rows.append((len(rows), name, t, s.worlds(t)[k], lv, group))
    pairs, _ = level_pairs(rows, "seed")
    board = level_leaderboard(names, pairs, anchor=anchor, bootstrap=200, seed=s.base_seed)
    wins = {a: {b: [] for b in names if b != a} for a in names}
    by_group: dict = {}
    for x, y in pairs:
        sx = 1.0 if x[4] > y[4] else 0.0 if x[4] < y[4] else 0.5
        wins[x[1]][y[1]].append(sx)
        wins[y[1]][x[1]].append(1.0 - sx)
        g = by_group.setdefault(x[5], {})
        g.setdefault(x[1], {}).setdefault(y[1], []).append(sx)
        g.setdefault(y[1], {}).setdefault(x[1], []).append(1.0 - sx)
    rates = {a: {b: (round(float(np.mean(v)), 4) if v else None) for b, v in d.items()} for a, d in wins.items()}
    group_rates = {g: {a: {b: round(float(np.mean(v)), 4) for b, v in d.items()} for a, d in m.items()}
                   for g, m in by_group.items()}
    # the counts behind each rate, so a reader can see how close a rate is to a threshold in pairs, not just in %
    counts = {a: {b: {"wins": v.count(1.0), "ties": v.count(0.5), "losses": v.count(0.0)} for b, v in d.items()}
              for a, d in wins.items()}
    return {"pairs": len(pairs), "win_rates": rates, "win_rates_by_group": group_rates, "head_to_head": counts,
            "elo": {r["name"]: r["elo"] for r in board["agents"]}, "anchor": board["anchor"],
            "leaderboard": board["agents"]}


def lambda_sweep(spec: AgentSpec, s: Settings, refs: dict, bias: np.ndarray, at_own: dict,
                 cache: Optional[EpisodeCache] = None) -> dict:
    """Mean level (over tasks and worlds, on the task asked for) for each lambda; ``at_own`` = the goal-following
    levels at the agent's own lambda (not replayed)."""
    own = float(spec.settings["cond_scale"])
    out = {}
    for lam in s.lambdas:
        asked = own_levels(at_own if lam == own else goal_following(spec, s, refs, bias, lam, cache, own_only=True),
                           s)
        per_task = {t: round(float(np.mean([asked[(t, k)] for k in range(s.episodes)])), 3) for t in s.tasks}
        out[str(lam)] = {"mean": round(float(np.mean(list(per_task.values()))), 3), "per_task": per_task}
    return out


def goal_space(spec: AgentSpec, refs: dict) -> dict:
    """The goal embedding (the encoder's mean) of every reference, its 2-D PCA and the leave-one-out
    nearest-centroid task accuracy."""
    agent = groot_agent(spec)
    labels = [t for t in refs for _ in refs[t]]
    agent.reset([v for t in refs for v in refs[t]])
    g = agent.goal[:, 0].float().cpu().numpy().astype(np.float64)  # (n, d)
    centred = g - g.mean(0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    xy = centred @ vt[:2].T
    var = sv ** 2 / max(float((sv ** 2).sum()), 1e-300)
    tasks = sorted(set(labels))
    y = np.array([tasks.index(t) for t in labels])
    correct = 0
    for i in range(len(g)):
        cents = []
        for k in range(len(tasks)):
            m = (y == k)
            m[i] = False
            cents.append(g[m].mean(0) if m.any() else np.full(g.shape[1], np.inf))
        correct += int(np.argmin([np.linalg.norm(g[i] - c) for c in cents]) == y[i])
    return {"labels": labels, "xy": np.round(xy, 5).tolist(), "explained": [round(float(v), 4) for v in var[:2]],
            "nc_accuracy": round(correct / len(g), 4), "chance": round(1 / len(tasks), 4),
            "spread": round(float(np.linalg.norm(centred, axis=1).mean()), 6)}


def compose(a: np.ndarray, b: np.ndarray, half: int = COMPOSE_HALF) -> np.ndarray:
    """A reference that shows task a then task b: the last ``half`` active frames of each, a first."""
    from groot.frames import active_frames

    return np.concatenate([active_frames(a)[-half:], active_frames(b)[-half:]])


def composition(spec: AgentSpec, s: Settings, refs: dict, bias: np.ndarray, single: dict,
                cache: Optional[EpisodeCache] = None) -> list[dict]:
    """For each pair (a, b) (sharing a start): mean levels on a and on b given the composed reference, in a's
    worlds, beside a's and b's own references' there."""
    out = []
    for a, b in s.pairs():
        seeds = s.worlds(a)
        runs = [Run(a, seeds[k], k, compose(refs[a][k % s.refs_per_task], refs[b][k % s.refs_per_task]),
                    f"{a}+{b}/{k % s.refs_per_task}") for k in range(s.episodes)]
        play(spec, runs, s, bias, cache=cache)

        def mean(rows: list[dict], task: str) -> float:
            return round(float(np.mean([r[task] for r in rows])), 3)

        # each single reference in a's worlds: from the matrix where it was played (without --matrix GROOT the
        # agent plays its own reference only, so b's reference in a's worlds is played here, as the matrix would)
        alone = {(ref, k): Run(ref, seeds[k], k, refs[ref][k % s.refs_per_task], f"{ref}/{k % s.refs_per_task}")
                 for ref in (a, b) for k in range(s.episodes) if (ref, a, k) not in single}
        play(spec, list(alone.values()), s, bias, cache=cache)

        given = {(ref, k): single[(ref, a, k)] if (ref, a, k) in single else alone[(ref, k)].levels
                 for ref in (a, b) for k in range(s.episodes)}
        row = {"a": a, "b": b, "composed": {t: mean([r.levels for r in runs], t) for t in (a, b)}}
        for ref in (a, b):
            row[f"given_{ref}"] = {t: mean([given[(ref, k)] for k in range(s.episodes)], t) for t in (a, b)}
        out.append(row)
    return out


def goal_tv(agent: GrootAgent, ref_a: np.ndarray, ref_b: np.ndarray, seed: int, steps: int = 100,
            bias: Optional[np.ndarray] = None, cond_scale: Optional[float] = None,
            env: Optional[object] = None) -> float:
    """Mean total-variation distance between the agent's button distributions (the ones it samples from, condition
    scale included) under reference a and under reference b, over ``steps`` steps of one world (``env``, by default
    a shared-start one). Both copies see the same frames and previous actions: the world is driven by the actions
    sampled under a."""
    import torch

    from groot import actions as A
    from groot.agent import GrootAgent, gumbel_max

    from ..sim.env import SimEnv
    from ..sim.tasks.shared import SHARED_START_TASKS, shared_start_task

    twins = [GrootAgent(agent.model, device=agent.device, temperature=agent.temperature) for _ in range(2)]
    for twin, ref in zip(twins, (ref_a, ref_b)):
        twin.reset(ref, bias_video=bias, cond_scale=cond_scale if bias is not None else None, seed=seed)
    if env is None:
        env = SimEnv(shared_start_task(SHARED_START_TASKS[0]), seed=seed, render_size=FAST, max_steps=steps)
    obs, info = env.reset()
    gen = torch.Generator().manual_seed(seed)
    tvs = []

    def act(t: int, obs: list, _infos: list) -> list[dict]:
        (lb_a, lc_a), (lb_b, _) = (twin.action_logits({"pov": obs[0]["pov"]}) for twin in twins)
        p_a = torch.softmax(lb_a.double() / twins[0].temperature, -1)
        p_b = torch.softmax(lb_b.double() / twins[1].temperature, -1)
        tvs.append(0.5 * float((p_a - p_b).abs().sum()))
        action = A.agent_to_env(int(gumbel_max(lb_a, gen, twins[0].temperature)),
                                int(gumbel_max(lc_a, gen, twins[0].temperature)))
        for twin in twins:
            twin.observe(action)
        return [action]

    run_episodes([env], act, steps, [obs], [info])
    return float(np.mean(tvs))


def claims(result: dict) -> dict:
    """The issues' claims (13's three; 31's level fraction in the groups regime), each with its value, threshold and
    whether it is met (None: not measured)."""
    out = {}
    rates = result.get("tournament", {}).get("win_rates", {})
    wr = rates.get("GROOT", {}).get(ANCHOR)
    out["groot_beats_vpt"] = {"value": wr, "threshold": WIN_RATE_CLAIM, "met": None if wr is None else wr >= WIN_RATE_CLAIM}
    m = result.get("goal_following", {}).get("GROOT")
    if m is not None:
        best = m["diagonal_best"]
        share = GROUP_DIAGONAL_CLAIM if "groups" in m else DIAGONAL_CLAIM
        need = math.ceil(share * len(best) - 1e-9)
        out["diagonal"] = {"value": sum(best), "threshold": need, "of": len(best), "met": sum(best) >= need}
    frac = result.get("level_fraction", {}).get("GROOT")
    if frac is not None and result.get("settings", {}).get("regime", "groups") == "groups":
        out["level_fraction"] = {"value": frac["mean"], "threshold": LEVEL_FRACTION_CLAIM,
                                 "met": frac["mean"] >= LEVEL_FRACTION_CLAIM}
    sweep = result.get("lambda_sweep")
    if sweep and "0.0" in sweep and len(sweep) > 1:
        # the positive lambda with the highest mean level (the smallest such lambda on a tie)
        best = max(((float(k), v["mean"]) for k, v in sweep.items() if float(k) > 0), key=lambda kv: (kv[1], -kv[0]))
        out["lambda"] = {"value": {"best_lambda": best[0], "best": best[1], "at_0": sweep["0.0"]["mean"]},
                         "met": best[1] > sweep["0.0"]["mean"]}
    return out


# ---------------------------------------------------------------------------------------------- the whole run
def resolve_specs(names: Sequence[str], checkpoints: Optional[dict[str, str]] = None,
                  cond_scales: Optional[dict[str, float]] = None,
                  temperatures: Optional[dict[str, float]] = None) -> dict[str, AgentSpec]:
    """Built-in agents by name; ``checkpoints`` {name: file} swaps a groot-kind agent's checkpoint, ``cond_scales``
    {name: lambda} its condition scale and ``temperatures`` {name: T} its sampling temperature (both chosen on
    validation worlds for a new checkpoint; T = 0 takes the likeliest action)."""
    from ..suggest import did_you_mean
    from ..agents.registry import BUILTIN, make_spec

    checkpoints, cond_scales, temperatures = checkpoints or {}, cond_scales or {}, temperatures or {}
    overrides = (("--cond-scale", "cond_scale", "condition scale", cond_scales),
                 ("--temperature", "temperature", "sampling temperature", temperatures))
    specs = {}
    for name in names:
        if name not in BUILTIN:
            raise RolloutError(f"unknown agent {name!r}{did_you_mean(name, AGENTS)}: the evaluation plays built-in "
                               f"agents ({', '.join(AGENTS)})")
        specs[name] = builtin_spec(name, checkpoints.get(name))
        for flag, key, what, given in overrides:
            if name in given:
                if specs[name].kind != "groot":
                    raise RolloutError(f"{flag} {name}=...: {name!r} is kind {specs[name].kind!r}, it has no {what}")
                specs[name] = make_spec(name, "groot", {**specs[name].settings, key: given[name]})
    for flag, given in (("--checkpoint", checkpoints), ("--cond-scale", cond_scales), ("--temperature", temperatures)):
        for name in given:
            if name not in specs:
                raise RolloutError(f"{flag} {name}=...: {name!r} is not among the evaluated agents")
    return specs


def evaluate(specs: dict[str, AgentSpec], s: Settings, out: Optional[Path] = None,
             log: Callable[[str], None] = lambda m: None) -> dict:
    """Every measurement on the agents of ``specs`` (figures and evaluation.json in ``out``)."""
    import time

    t0 = time.perf_counter()
    log(f"references: {s.refs_per_task} per task for {len(s.tasks)} tasks")
    refs = shared_references(s.tasks, s.refs_per_task, s.ref_steps, None if out is None else out / "references.npz",
                             s.regime)
    bias = make_bias(FAST)[0]
    cache = EpisodeCache(out)
    if len(cache):
        log(f"resuming: {len(cache)} episodes already played in {cache.path}")
    levels, tools = {}, {}
    for name, spec in specs.items():
        sees = spec.kind == "groot" and groot_agent(spec).conditioned
        what = ((f"{len(s.tasks)} tasks' references x" if s.plays_matrix(name) else "its task's own reference x")
                if sees else "no reference," if spec.kind == "groot" else f"{len(s.tasks)} tasks x")
        log(f"{name}: {what} {s.episodes} worlds, {s.steps} steps, scored on "
            + (f"{len(s.tasks)} rubrics" if s.regime == "shared-start" else "the rubrics of its group"))
        runs = goal_runs(spec, s, refs, bias, cache=cache, own_only=not s.plays_matrix(name))
        levels[name] = {key: run.levels for key, run in runs.items()}
        tools[name] = tool_choice(runs, s)
    seeds = ([evaluation_seed(s.base_seed, k) for k in range(s.episodes)] if s.regime == "shared-start"
             else {t: s.worlds(t) for t in s.tasks})
    result: dict = {"settings": {**asdict(s), "seeds": seeds}, "goal_following": {}, "tool_choice": tools}
    for name, lv in levels.items():
        if specs[name].kind == "groot" and s.plays_matrix(name):
            result["goal_following"][name] = goal_matrices(lv, s)
    diag = {name: own_levels(lv, s) for name, lv in levels.items()}
    result["level_fraction"] = {name: level_fraction(d, s) for name, d in diag.items()}
    if len(diag) > 1:
        result["tournament"] = tournament(diag, s)
    for name, spec in specs.items():
        if spec.kind == "groot":
            group = max(s.groups(), key=len)         # two tasks of one start, in its first world
            a, b = group[0], group[-1]
            lam = float(spec.settings["cond_scale"])
            seed = s.worlds(a)[0]
            env = None if s.regime == "shared-start" else s.make_env(a, seed, s.tv_steps)
            tv = goal_tv(groot_agent(spec), refs[a][0], refs[b][0], seed, s.tv_steps, bias if lam > 0 else None, lam,
                         env)
            result.setdefault("goal_tv", {})[name] = {"tasks": [a, b], "steps": s.tv_steps, "tv": tv}
        if spec.kind == "groot" and groot_agent(spec).conditioned:
            result.setdefault("goal_space", {})[name] = goal_space(spec, refs)
    if "GROOT" in specs:
        log(f"GROOT: condition scale sweep {', '.join(map(str, s.lambdas))}")
        result["lambda_sweep"] = lambda_sweep(specs["GROOT"], s, refs, bias, levels["GROOT"], cache)
        if s.pairs():
            log(f"GROOT: composed references {', '.join(f'{a}+{b}' for a, b in s.pairs())}")
            result["composition"] = composition(specs["GROOT"], s, refs, bias, levels["GROOT"], cache)
    result["claims"] = claims(result)
    result["seconds"] = round(time.perf_counter() - t0, 1)
    if out is not None:
        from .evaluate_plots import write_figures

        out.mkdir(parents=True, exist_ok=True)
        result["figures"] = write_figures(result, out)
        (out / "evaluation.json").write_text(json.dumps(result, indent=2))
    return result
