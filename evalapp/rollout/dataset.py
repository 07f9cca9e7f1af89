"""Training episodes for GROOT from the embedded world: scripted experts (plus free travel and random play)
written in groot's episode format (``groot/data.py``: frames.npy + actions.jsonl + meta.json per folder).

Why here: ``evalapp/rollout`` is the one place that puts an agent in a world; groot itself imports nothing
from evalapp. Frames come from the env's fast path (``render_size=(S, S)``: the agent's squashed 70-degree
view, the same image ``agent_view`` gives from a 640x360 frame), so they are exactly what the policy sees
at evaluation time. Line t of actions.jsonl is the action taken after seeing frame t.

World seeds live in their own namespace (``dataset_seed``) and are checked against the evaluation seeds
(``runner.world_seed`` for base seeds 0..9, episodes 0..999, of every task and of the shared start that
``evaluate-agents`` plays in) and the reference-video seeds (the rollouts' and the shared-start ones), so no
evaluation world is ever trained on.

    evalapp dataset --out /tmp/groot-data --episodes-per-task 3 --steps 300 --seed 0
    evalapp dataset --out /tmp/groot-shared --regime shared-start --episodes-per-task 8 --steps 300
    evalapp dataset --out /tmp/groot-groups --regime groups --episodes-per-task 8 --steps 600

Regimes: ``per-task`` (each task in the world its own precondition builds: the frames alone tell the task),
``shared-start`` (the tasks of ``evalapp.sim.tasks.shared.SHARED_START_TASKS`` from one start: episode k of
every task uses the same world seed, biome, inventory and animals, so only the goal tells them apart; free
travel and random play start there too), ``both``, and ``groups`` (all 30 tasks, each from its group's start,
evalapp/sim/tasks/groups.py, as the arena's rollouts play them: episode k of a group's five tasks shares one world
seed; free travel and random play start from the six group starts in turn).
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence, Union

import click

from ..cli.params import WholeNumber

if TYPE_CHECKING:  # for annotations only: the functions import numpy and the simulator where they use them
    import numpy as np

    from ..sim.env import SimEnv

SEED_OFFSET = 10_000          # dataset world seeds are >= this (the brief's convention) ...
EVAL_BASE_SEEDS = range(10)   # ... and never equal an evaluation seed of these base seeds
EVAL_EPISODES = 1000          # ... for episodes 0..999
LINGER = 20                   # steps kept after an expert first reaches the top rung (then the episode stops)
SLIP_WINDOW = 60              # a shared-start expert's tool slips happen in its first this many steps, where the
                              # tool is chosen (the choice only the goal can make)
TRAVEL_BIOMES = ("plains", "forest", "stone_shore", "village", "sea")
REGIMES = ("per-task", "shared-start", "both", "groups")
SHARED = "shared-start"       # the seed namespace of shared-start episodes (one seed per episode index, all tasks)
GROUPS = "groups"             # group-start episodes; seed namespace "group:<group>" (one seed per index and group)
DEFAULT_SIZE = 128            # groot's small preset input


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to make: ``kind`` is ``expert`` (task's scripted expert), ``travel`` or ``random``."""

    kind: str
    task: Optional[str]      # None for travel/random (free play in ``biome``)
    biome: Optional[str]
    index: int               # episode number within its (kind, task)
    seed: int                # world seed
    steps: int
    size: int
    folder: str
    regime: str = "per-task"  # "shared-start": the task from evalapp.sim.tasks.shared's common start; "groups"
    slips: int = 0           # shared-start and group-start experts: tool slips (``run_episode``)
    group: Optional[str] = None  # groups regime: the group whose start the episode plays from


_EVAL_SEEDS: Optional[set] = None


def _eval_seeds() -> set:
    """Every world seed the rollout (and the reference videos) could use for the default base seeds."""
    global _EVAL_SEEDS
    if _EVAL_SEEDS is None:
        from ..sim.tasks import SIM_TASK_IDS
        from ..sim.tasks.shared import SHARED_START_TASKS
        from .policies import stable_int
        from .references import BIAS, reference_seed, shared_start_reference_seed, task_reference_seed
        from .runner import world_seed

        # the rollouts' worlds (per task) and the evaluation's shared-start worlds (evaluate.evaluation_seed)
        seeds = {world_seed(b, t, k) for b in EVAL_BASE_SEEDS for t in (*SIM_TASK_IDS, SHARED)
                 for k in range(EVAL_EPISODES)}
        seeds |= {reference_seed(t) for t in SIM_TASK_IDS} | {stable_int("reference", BIAS)}
        seeds |= {shared_start_reference_seed(t, k) for t in SHARED_START_TASKS for k in range(EVAL_EPISODES)}
        seeds |= {task_reference_seed(t, k) for t in SIM_TASK_IDS for k in range(EVAL_EPISODES)}
        _EVAL_SEEDS = seeds
    return _EVAL_SEEDS


def dataset_seed(base_seed: int, name: str, episode: int) -> int:
    """World seed of training episode ``episode`` of ``name`` (a task id, "travel" or "random"): its own
    hash namespace offset past SEED_OFFSET, re-drawn in the (astronomically rare) case it hits an eval seed."""
    from .policies import stable_int

    taken = _eval_seeds()
    salt = 0
    while True:
        s = SEED_OFFSET + stable_int("dataset", base_seed, name, episode, salt) % (2**31 - 1 - SEED_OFFSET)
        if s not in taken:
            return s
        salt += 1


def plan_dataset(out: Path, tasks: Sequence[str], episodes_per_task: int, steps: int, seed: int,
                 travel: int, random_episodes: int, size: int = DEFAULT_SIZE,
                 regime: str = "per-task", slips: int = 0) -> list[EpisodeJob]:
    if regime not in REGIMES:
        raise ValueError(f"unknown regime {regime!r}: choose from {', '.join(REGIMES)}")
    jobs = []
    if regime == GROUPS:
        return _plan_groups(out, tasks, episodes_per_task, steps, seed, travel, random_episodes, size, slips)
    if regime in (SHARED, "both"):
        from ..sim.tasks.shared import SHARED_BIOME, SHARED_START_TASKS

        shared = [t for t in tasks if t in SHARED_START_TASKS]
        for k in range(episodes_per_task):
            s = dataset_seed(seed, SHARED, k)  # one world seed for episode k of every task: identical starts
            for t in shared:
                jobs.append(EpisodeJob("expert", t, SHARED_BIOME, k, s, steps, size, str(out / f"shared_{t}_{k:03d}"),
                                       SHARED, slips))
        for kind, n in (("travel", travel), ("random", random_episodes)):
            for k in range(n):
                jobs.append(EpisodeJob(kind, None, SHARED_BIOME, k, dataset_seed(seed, SHARED, k), steps, size,
                                       str(out / f"shared_{kind}_{k:03d}"), SHARED))
        if regime == SHARED:
            return jobs
    for t in tasks:
        for k in range(episodes_per_task):
            jobs.append(EpisodeJob("expert", t, None, k, dataset_seed(seed, t, k), steps, size,
                                   str(out / f"{t}_{k:03d}")))
    for kind, n in (("travel", travel), ("random", random_episodes)):
        for k in range(n):
            jobs.append(EpisodeJob(kind, None, TRAVEL_BIOMES[k % len(TRAVEL_BIOMES)], k,
                                   dataset_seed(seed, kind, k), steps, size, str(out / f"{kind}_{k:03d}")))
    return jobs


def _plan_groups(out: Path, tasks: Sequence[str], episodes_per_task: int, steps: int, seed: int, travel: int,
                 random_episodes: int, size: int, slips: int) -> list[EpisodeJob]:
    from ..sim.tasks import SPECS
    from ..sim.tasks.groups import GROUP_STARTS

    jobs = []
    for k in range(episodes_per_task):
        for t in tasks:
            g = SPECS[t].group
            jobs.append(EpisodeJob("expert", t, GROUP_STARTS[g].biome, k, dataset_seed(seed, f"group:{g}", k), steps,
                                   size, str(out / f"groups_{t}_{k:03d}"), GROUPS, slips, g))
    groups = list(GROUP_STARTS)
    for kind, n in (("travel", travel), ("random", random_episodes)):
        for k in range(n):
            g = groups[k % len(groups)]
            jobs.append(EpisodeJob(kind, None, GROUP_STARTS[g].biome, k, dataset_seed(seed, f"{kind}:{g}", k), steps,
                                   size, str(out / f"groups_{kind}_{k:03d}"), GROUPS, 0, g))
    return jobs


def _travel_action(env: SimEnv, rng: np.random.Generator, t: int, state: dict) -> dict:
    """Free travel as the bias video does it: walk, sprint in bursts, turn smoothly, jump at walls."""
    import numpy as np

    from ..sim.actions import noop

    if t % 16 == 0:
        state["turn"] = float(rng.uniform(-6, 6))
    a = noop()
    a["forward"], a["sprint"] = 1, int(t % 40 < 20)
    a["jump"] = int(bool(env.player.body.hit_wall))
    a["camera"] = np.array([float(np.clip(-env.player.pitch, -3, 3)), state.get("turn", 0.0)])
    return a


def _slip_steps(job: EpisodeJob) -> set:
    """The steps at which a shared-start expert's selected hotbar slot is changed behind its back (DART's idea:
    perturb the expert's states and record the expert's correction). The only data that shows the task's tool
    chosen is the one key press at the start, so a policy whose first choice goes wrong (or that later presses a
    stray hotbar key) lands in states no episode shows; each slip is one such state followed by the expert
    selecting its slot again. Seeded by the world seed and the task, apart from the expert's own draws."""
    import zlib

    import numpy as np

    if job.slips <= 0 or job.kind != "expert" or job.regime not in (SHARED, GROUPS):
        return set()
    rng = np.random.default_rng([job.seed, 2, zlib.crc32(str(job.task).encode())])
    return set(rng.choice(SLIP_WINDOW, size=min(job.slips, SLIP_WINDOW), replace=False).tolist())


def _slip(env: SimEnv, rng: np.random.Generator) -> dict:
    """A hotbar key other than the selected slot's, pressed in the world; the episode records a null action in
    its place, so behaviour cloning (which drops null actions) never learns to slip, only to recover."""
    from ..sim.actions import noop

    held = env.player.inventory.selected
    a = noop()
    a[f"hotbar.{int(rng.choice([s for s in range(9) if s != held])) + 1}"] = 1
    return a


def run_episode(job: EpisodeJob) -> dict:
    """Play one episode and write it (atomically: a temp folder renamed at the end). Returns its meta."""
    import numpy as np

    from groot.data import write_episode

    from ..sim.actions import noop
    from ..sim.env import make_env
    from ..sim.tasks.base import finished
    from .agents import SETTINGS
    from .policies import random_action

    final = Path(job.folder)
    if (final / "meta.json").is_file():  # made by an earlier run: resumable
        return json.loads((final / "meta.json").read_text())
    t0 = time.perf_counter()
    where = {"biome": job.biome} if job.task is None and job.biome else {}
    if job.regime == SHARED:
        from ..sim.env import SimEnv
        from ..sim.tasks.shared import shared_start_task

        # free travel and random play start from the shared start too (run_and_explore's scorer only rides along:
        # their meta says task None)
        env = SimEnv(shared_start_task(job.task or "run_and_explore"), seed=job.seed,
                     render_size=(job.size, job.size), max_steps=job.steps)
    elif job.regime == GROUPS:
        from ..sim.tasks.groups import group_tasks

        # travel and random play: the group's start, with its first task's scorer riding along unread
        env = make_env(job.task or group_tasks(job.group)[0], seed=job.seed, render_size=(job.size, job.size),
                       max_steps=job.steps, start="group")
    else:
        env = make_env(job.task, seed=job.seed, render_size=(job.size, job.size), max_steps=job.steps, **where)
    obs, info = env.reset()
    rng = np.random.default_rng(job.seed)
    screen_rng = np.random.default_rng([job.seed, 1])
    expert = None
    if job.kind == "expert":
        from ..sim.experts import make_expert
        from ..sim.experts.shared import make_shared_start_expert, make_start_expert

        expert = (make_shared_start_expert(job.task) if job.regime == SHARED else
                  make_start_expert(env.task) if job.regime == GROUPS else make_expert(job.task))
        expert.reset(env)
    frames, actions, state = [], [], {}
    slips, slip_rng, slipped = _slip_steps(job), np.random.default_rng([job.seed, 3]), []
    level, success, top_at = 0, False, None
    scored = job.task is not None  # a shared-start travel episode's env carries a scorer that is not its own
    for t in range(job.steps):
        slip = t in slips
        if slip:
            held = env.player.inventory.selected
            a = _slip(env, slip_rng)
            expert.slipped(held)
            slipped.append(t)
        elif expert is not None:
            a = expert(obs, env)
        elif job.kind == "travel":
            a = _travel_action(env, rng, t, state)
        else:
            a = random_action(rng, screen_rng, {k: v[1] for k, v in SETTINGS["random"].items()})
        frames.append(obs["pov"])
        taken = noop() if slip else a  # a slip is recorded as the null action
        actions.append({k: (np.asarray(v, dtype=np.float64).tolist() if k == "camera" else int(v))
                        for k, v in taken.items()})
        obs, _r, _te, trunc, info = env.step(a)
        if scored:
            level = max(level, int(info.get("level", 0) or 0))
            success = success or bool(info.get("success"))
            if finished(info) and top_at is None:  # linger after the top rung and success, whichever comes last
                top_at = t
        if trunc or (top_at is not None and t - top_at >= LINGER):
            break
    meta = {**asdict(job), "frames": len(frames), "level": level, "success": success,
            "max_level": int(info.get("max_level", 0) or 0) if scored else 0,
            "seconds": round(time.perf_counter() - t0, 2)}
    meta.pop("folder")
    if job.slips:
        meta["slipped_at"] = slipped
    tmp = final.with_name(final.name + f".tmp{os.getpid()}")
    write_episode(tmp, np.stack(frames), actions, meta)
    if final.exists():
        import shutil

        shutil.rmtree(final)
    os.replace(tmp, final)
    return meta


def _init_worker(threads: int) -> None:
    os.environ.setdefault("NUMBA_NUM_THREADS", str(threads))
    try:
        import numba

        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    except Exception:  # noqa: BLE001 - numba is only the renderer's speed-up here
        pass


def make_dataset(out: Union[str, Path], tasks: Optional[Sequence[str]] = None, episodes_per_task: int = 3, steps: int = 300,
                 seed: int = 0, travel: Optional[int] = None, random_episodes: Optional[int] = None,
                 workers: int = 2, size: int = DEFAULT_SIZE,
                 progress: Optional[Callable[[dict], None]] = None, regime: str = "per-task",
                 slips: int = 0) -> dict:
    """Make the data set in ``out`` (resumable: finished episodes are kept). ``tasks`` defaults to every task
    of ``SIM_TASK_IDS`` that has a scripted expert; ``travel``/``random_episodes`` default to
    ``episodes_per_task * 2`` each. Returns a summary (episodes, frames, per-task success, bytes, seconds)."""
    from ..sim.experts import EXPERTS
    from ..sim.tasks import SIM_TASK_IDS

    out = Path(out)
    if tasks is None:
        tasks = [t for t in SIM_TASK_IDS if t in EXPERTS]
    if regime not in REGIMES:
        raise ValueError(f"unknown regime {regime!r}: choose from {', '.join(REGIMES)}")
    bad = [t for t in tasks if t not in EXPERTS]
    if bad:
        raise ValueError(f"no scripted expert for {', '.join(bad)} (experts exist for: {', '.join(sorted(EXPERTS))})")
    if episodes_per_task < 0 or steps < 2 or workers < 1 or not 0 <= slips <= SLIP_WINDOW:
        raise ValueError(f"episodes-per-task must be >= 0, steps >= 2, workers >= 1, slips 0..{SLIP_WINDOW}")
    if slips and regime == "per-task":
        raise ValueError("--slips acts on shared- and group-start experts: use --regime shared-start, both or groups")
    travel = episodes_per_task * 2 if travel is None else travel
    random_episodes = episodes_per_task * 2 if random_episodes is None else random_episodes
    out.mkdir(parents=True, exist_ok=True)
    jobs = plan_dataset(out, tasks, episodes_per_task, steps, seed, travel, random_episodes, size, regime, slips)
    if not jobs:
        raise ValueError(f"nothing to make: no task of {', '.join(tasks)} has a shared start")
    t0 = time.perf_counter()
    metas = []
    if workers == 1:
        _init_worker(max(1, os.cpu_count() or 1))
        for j in jobs:
            metas.append(run_episode(j))
            if progress:
                progress(metas[-1])
    else:
        import multiprocessing as mp

        threads = max(1, (os.cpu_count() or 1) // workers)
        with mp.get_context("spawn").Pool(workers, initializer=_init_worker, initargs=(threads,)) as pool:
            for m in pool.imap_unordered(run_episode, jobs):
                metas.append(m)
                if progress:
                    progress(m)
    per_task: dict = {}
    for m in metas:
        key = m["task"] or m["kind"]
        if m.get("regime") in (SHARED, GROUPS):
            key = f"{'shared' if m['regime'] == SHARED else 'groups'}:{key}"
        d = per_task.setdefault(key, {"episodes": 0, "frames": 0, "success": 0, "mean_level": 0.0})
        d["episodes"] += 1
        d["frames"] += m["frames"]
        d["success"] += int(bool(m["success"]))
        d["mean_level"] += m["level"]
    for d in per_task.values():
        d["mean_level"] = round(d["mean_level"] / d["episodes"], 2)
    nbytes = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    summary = {"out": str(out), "episodes": len(metas), "frames": sum(m["frames"] for m in metas),
               "bytes": nbytes, "seconds": round(time.perf_counter() - t0, 1), "seed": seed, "steps": steps,
               "size": size, "regime": regime, "slips": slips, "per_task": per_task}
    (out / "dataset.json").write_text(json.dumps(summary, indent=2))
    return summary


@click.command("dataset", epilog="Example: evalapp dataset --out /tmp/groot-data --episodes-per-task 3 --steps 300")
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder for the episode folders (groot's format; do not commit it).")
@click.option("--episodes-per-task", default=3, show_default=True, type=WholeNumber(0))
@click.option("--steps", default=300, show_default=True, type=WholeNumber(2),
              help="Most steps per episode (an expert's episode stops 20 steps after its top rung).")
@click.option("--seed", default=0, show_default=True, type=WholeNumber(), help="Base seed of the dataset's world seeds.")
@click.option("--tasks", default="all", show_default=True, help="all | group:G | comma-separated task ids.")
@click.option("--travel", default=None, type=WholeNumber(0),
              help="Free-travel episodes (default 2 x episodes-per-task).")
@click.option("--random", "random_episodes", default=None, type=WholeNumber(0),
              help="Random-agent episodes (default 2 x episodes-per-task).")
@click.option("--size", default=DEFAULT_SIZE, show_default=True, type=WholeNumber(16, 640),
              help="Square frame size (the model's input: 128 for groot's small preset).")
@click.option("--workers", default=2, show_default=True, type=WholeNumber(1, 64))
@click.option("--regime", default="per-task", show_default=True, type=click.Choice(REGIMES),
              help="per-task: each task in its own world; shared-start: the shared-start tasks from identical "
                   "starts (same seed, biome, inventory); both; groups: every task from its group's start, as the "
                   "arena plays it, with travel and random play from the six group starts.")
@click.option("--slips", default=0, show_default=True, type=WholeNumber(0, SLIP_WINDOW),
              help=f"Shared-start experts: this many times in the first {SLIP_WINDOW} steps the selected hotbar slot "
                   "is changed behind the expert's back (recorded as a null action) and the expert selects its "
                   "own again: recoveries for the policy to learn.")
def dataset_cmd(out: Path, episodes_per_task: int, steps: int, seed: int, tasks: str, travel: Optional[int],
                random_episodes: Optional[int], size: int, workers: int, regime: str, slips: int) -> None:
    """Make GROOT training episodes: scripted experts on every task with one, plus free travel and random play,
    in world seeds no evaluation episode uses."""
    from .runner import resolve_tasks

    task_ids = resolve_tasks(tasks)  # an unknown task is a RolloutError: the evalapp group reports it

    def progress(m: dict) -> None:
        click.echo(f"{m['kind']:>6} {m['task'] or m['biome']:<32} seed {m['seed']:<10} {m['frames']:>4} frames "
                   f"level {m['level']}/{m['max_level']} {'success' if m['success'] else ''} ({m['seconds']} s)",
                   err=True)

    try:
        summary = make_dataset(out, task_ids, episodes_per_task, steps, seed, travel, random_episodes, workers,
                               size, progress=progress, regime=regime, slips=slips)
    except (ValueError, OSError) as e:
        raise click.ClickException(str(e)) from None
    click.echo(json.dumps({k: v for k, v in summary.items() if k != "per_task"}))
