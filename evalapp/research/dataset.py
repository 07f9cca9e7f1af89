"""Training episodes for GROOT from the embedded world: scripted experts (plus free travel and random play)
written in groot's episode format (``groot/data.py``: frames.npy + actions.jsonl + meta.json per folder).

Why here: groot imports nothing from evalapp; the episodes are played by ``evalapp.agents.episodes.run_episodes``,
the one place that puts an agent in a world. Frames come from the env's fast path (``render_size=(S, S)``: the agent's squashed 70-degree
view, the same image ``agent_view`` gives from a 640x360 frame), so they are exactly what the policy sees
at evaluation time. Line t of actions.jsonl is the action taken after seeing frame t.

World seeds live in their own namespace (``agents.seeds.dataset_seed``) and are checked against the evaluation seeds
(``agents.seeds.world_seed`` for base seeds 0..9, episodes 0..999, of every task and of the shared start that
``evaluate-agents`` plays in) and the reference-video seeds (the rollouts' and the shared-start ones), so no
evaluation world is ever trained on.

    evalapp dataset --out /tmp/groot-data --episodes-per-task 3 --steps 300 --seed 0   (evalapp/cli/research.py)
    evalapp dataset --out /tmp/groot-shared --regime shared-start --episodes-per-task 8 --steps 300
    evalapp dataset --out /tmp/groot-groups --regime groups --episodes-per-task 8 --steps 600

Regimes: ``per-task`` (each task in the world its own precondition builds: the frames alone tell the task),
``shared-start`` (the tasks of ``evalapp.sim.tasks.shared.SHARED_START_TASKS`` from one start: episode k of
every task uses the same world seed, biome, inventory and animals, so only the goal tells them apart; free
travel and random play start there too), ``both``, and ``groups`` (all 30 tasks, each from its group's start,
evalapp/sim/tasks/groups.py, as the arena's rollouts play them: episode k of a group's five tasks shares one world
seed; free travel and random play start from the six group starts in turn), and ``reference-start`` (each task from its own
precondition in the biome its generated references are filmed in, ``agents.references.reference_biome``: the kind
of video ``evaluate-agents``' groups regime gives GROOT as the goal, so the encoder has seen one in training;
seed namespace "reference-start:<task>").
"""
from __future__ import annotations

import json
import os
import time
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence, Union

from ..agents.seeds import SHARED, dataset_seed

if TYPE_CHECKING:  # for annotations only: the functions import numpy and the simulator where they use them
    import numpy as np

    from ..sim.env import SimEnv

LINGER = 20                   # steps kept after an expert first reaches the top rung (then the episode stops)
SLIP_WINDOW = 60              # a shared-start expert's tool slips happen in its first this many steps, where the
                              # tool is chosen (the choice only the goal can make)
MAX_NOISE_DEG = 10.0          # camera noise is at most VPT's largest camera bin, per axis and step
INTERACT_KEYS = ("attack", "use", "drop", "inventory", "ESC", "sneak", "swapHands", "pickItem")  # steps that act on the
                              # world or a screen: no noise on those (a click lands where the expert aimed)
TRAVEL_BIOMES = ("plains", "forest", "stone_shore", "village", "sea")
REGIMES = ("per-task", "shared-start", "both", "groups", "reference-start")
REFERENCE_START = "reference-start"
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
    noise: float = 0.0       # expert episodes: camera noise (degrees, s.d.) executed but not recorded (``run_episode``)


def plan_dataset(out: Path, tasks: Sequence[str], episodes_per_task: int, steps: int, seed: int,
                 travel: int, random_episodes: int, size: int = DEFAULT_SIZE,
                 regime: str = "per-task", slips: int = 0, noise: float = 0.0) -> list[EpisodeJob]:
    if regime not in REGIMES:
        raise ValueError(f"unknown regime {regime!r}: choose from {', '.join(REGIMES)}")
    jobs = []
    if regime == GROUPS:
        return _plan_groups(out, tasks, episodes_per_task, steps, seed, travel, random_episodes, size, slips, noise)
    if regime in (SHARED, "both"):
        from ..sim.tasks.shared import SHARED_BIOME, SHARED_START_TASKS

        shared = [t for t in tasks if t in SHARED_START_TASKS]
        for k in range(episodes_per_task):
            s = dataset_seed(seed, SHARED, k)  # one world seed for episode k of every task: identical starts
            for t in shared:
                jobs.append(EpisodeJob("expert", t, SHARED_BIOME, k, s, steps, size, str(out / f"shared_{t}_{k:03d}"),
                                       SHARED, slips, noise=noise))
        for kind, n in (("travel", travel), ("random", random_episodes)):
            for k in range(n):
                jobs.append(EpisodeJob(kind, None, SHARED_BIOME, k, dataset_seed(seed, SHARED, k), steps, size,
                                       str(out / f"shared_{kind}_{k:03d}"), SHARED))
        if regime == SHARED:
            return jobs
    if regime == REFERENCE_START:
        from ..agents.references import reference_biome

        for t in tasks:
            for k in range(episodes_per_task):
                jobs.append(EpisodeJob("expert", t, reference_biome(t), k,
                                       dataset_seed(seed, f"{REFERENCE_START}:{t}", k), steps, size,
                                       str(out / f"refstart_{t}_{k:03d}"), REFERENCE_START, noise=noise))
    else:
        for t in tasks:
            for k in range(episodes_per_task):
                jobs.append(EpisodeJob("expert", t, None, k, dataset_seed(seed, t, k), steps, size,
                                       str(out / f"{t}_{k:03d}"), noise=noise))
    for kind, n in (("travel", travel), ("random", random_episodes)):
        for k in range(n):
            jobs.append(EpisodeJob(kind, None, TRAVEL_BIOMES[k % len(TRAVEL_BIOMES)], k,
                                   dataset_seed(seed, kind, k), steps, size, str(out / f"{kind}_{k:03d}")))
    return jobs


def _plan_groups(out: Path, tasks: Sequence[str], episodes_per_task: int, steps: int, seed: int, travel: int,
                 random_episodes: int, size: int, slips: int, noise: float = 0.0) -> list[EpisodeJob]:
    from ..sim.tasks import SPECS
    from ..sim.tasks.groups import GROUP_STARTS

    jobs = []
    for k in range(episodes_per_task):
        for t in tasks:
            g = SPECS[t].group
            jobs.append(EpisodeJob("expert", t, GROUP_STARTS[g].biome, k, dataset_seed(seed, f"group:{g}", k), steps,
                                   size, str(out / f"groups_{t}_{k:03d}"), GROUPS, slips, g, noise))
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


def _noisy(a: dict, rng: np.random.Generator, sd: float) -> dict:
    """DART (Laskey et al. 2017): the expert's action with Gaussian camera noise, for the world to execute while
    the episode records the expert's own action, so that behaviour cloning sees the expert correct drift it did
    not cause, from states a clean expert never visits. Only steps that move the camera (or the mouse, on a
    screen) and walk are perturbed, and never two in a row, so that the expert's next move lands where it aims
    (a cursor is on its widget within a pixel before the click); a step that clicks, uses or presses a key is
    left as it is."""
    import numpy as np

    if any(int(a.get(k, 0)) for k in INTERACT_KEYS) or any(int(v) for k, v in a.items() if k.startswith("hotbar")):
        return a
    cam = np.asarray(a.get("camera", (0.0, 0.0)), dtype=np.float64)
    return {**a, "camera": np.clip(cam + rng.normal(0.0, sd, 2), -MAX_NOISE_DEG, MAX_NOISE_DEG)}


def run_episode(job: EpisodeJob) -> dict:
    """Play one episode and write it (atomically: a temp folder renamed at the end). Returns its meta."""
    import numpy as np

    from groot.data import write_episode

    from ..sim.actions import noop
    from ..sim.env import make_env
    from ..agents.episodes import Step, run_episodes
    from ..agents.policies import RandomPlayer, kind_random
    from ..agents.registry import SETTINGS
    from ..sim.tasks.base import finished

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
        if job.regime == REFERENCE_START and job.biome:
            env.biome = job.biome  # as references._expert_clip films it: the task's world in its variant biome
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
    player = expert if expert is not None else None if job.kind == "travel" else RandomPlayer(
        kind_random({k: v[1] for k, v in SETTINGS["random"].items()}), rng, screen_rng)
    frames, actions, state = [], [], {}
    slips, slip_rng, slipped = _slip_steps(job), np.random.default_rng([job.seed, 3]), []
    noise = job.noise if job.kind == "expert" else 0.0
    noise_rng, noisy = np.random.default_rng([job.seed, 4, zlib.crc32(str(job.task).encode())]), [0, False]
    score = {"level": 0, "success": False, "top_at": None}
    scored = job.task is not None  # a shared-start travel episode's env carries a scorer that is not its own

    def act(t: int, obs: list, _infos: list) -> list[dict]:
        slip = t in slips
        if slip:
            held = env.player.inventory.selected
            a = _slip(env, slip_rng)
            expert.slipped(held)
            slipped.append(t)
        elif player is not None:
            a = player(obs[0], env)
        else:
            a = _travel_action(env, rng, t, state)
        frames.append(obs[0]["pov"])
        taken = noop() if slip else a  # a slip is recorded as the null action
        actions.append({k: (np.asarray(v, dtype=np.float64).tolist() if k == "camera" else int(v))
                        for k, v in taken.items()})
        if noise and not slip and not noisy[1]:  # never two noisy steps running: the next one corrects
            executed = _noisy(a, noise_rng, noise)
            noisy[1] = executed is not a
            noisy[0] += noisy[1]
            return [executed]
        noisy[1] = False
        return [a]

    def after(s: Step) -> bool:
        if scored:
            score["level"] = max(score["level"], int(s.info.get("level", 0) or 0))
            score["success"] = score["success"] or bool(s.info.get("success"))
            if finished(s.info) and score["top_at"] is None:  # linger after the top rung and success, whichever last
                score["top_at"] = s.t
        return s.truncated or (score["top_at"] is not None and s.t - score["top_at"] >= LINGER)

    _, (info,) = run_episodes([env], act, job.steps, [obs], [info], after)
    level, success = score["level"], score["success"]
    if job.regime == REFERENCE_START and job.biome and level == 0:
        from dataclasses import replace

        # as references.make_task_reference: where the expert gets nowhere in the variant biome, the task's own
        return run_episode(replace(job, biome=None))
    meta = {**asdict(job), "frames": len(frames), "level": level, "success": success,
            "max_level": int(info.get("max_level", 0) or 0) if scored else 0,
            "seconds": round(time.perf_counter() - t0, 2)}
    meta.pop("folder")
    if job.slips:
        meta["slipped_at"] = slipped
    if noise:
        meta["noisy_steps"] = noisy[0]
    else:
        meta.pop("noise")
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
                 slips: int = 0, noise: float = 0.0) -> dict:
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
    if not 0 <= noise <= MAX_NOISE_DEG:
        raise ValueError(f"camera noise must be 0..{MAX_NOISE_DEG:g} degrees, not {noise:g}")
    if slips and regime in ("per-task", REFERENCE_START):
        raise ValueError("--slips acts on shared- and group-start experts: use --regime shared-start, both or groups")
    travel = episodes_per_task * 2 if travel is None else travel
    random_episodes = episodes_per_task * 2 if random_episodes is None else random_episodes
    out.mkdir(parents=True, exist_ok=True)
    jobs = plan_dataset(out, tasks, episodes_per_task, steps, seed, travel, random_episodes, size, regime, slips,
                        noise)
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
               "size": size, "regime": regime, "slips": slips, "noise": noise, "per_task": per_task}
    (out / "dataset.json").write_text(json.dumps(summary, indent=2))
    return summary
