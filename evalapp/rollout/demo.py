"""What ``evalapp up`` (``make run``) needs from rollouts: a demo set filmed in the embedded world when the
instance has no videos, and a worker process beside the server that runs the jobs started on the admin page.

Demo set (:func:`ensure_demo`): the built-in agents ``GROOT``, ``STEVE-1(visual)`` and ``VPT(bc)`` (the bundled
checkpoints of groot/weights/), ``scripted`` (the world's expert) and ``random`` on ``collect_wood`` and
``collect_dirt``, 2 episodes of 200 steps (10 s) each at the serving size (640x360, so that rollout jobs started
later at the same size and length are paired with them): 20 real rollout videos with programmatic levels, so the
judging page and the human and programmatic leaderboards show true data on a fresh instance, anchored at VPT(bc)
as the paper's are. It prints a line per reference video and per finished video while it films. Worker:
:func:`start_worker` runs ``evalapp worker`` as a child that exits
with its parent; :func:`stop_worker` ends it.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional

from ..agents.registry import PAPER_AGENTS
from ..media.video_format import SERVING

if TYPE_CHECKING:
    from ..store.db import Database

# the paper's agent and its two baselines (VPT(bc) is the leaderboard's anchor) beside the expert and a random floor
DEMO_AGENTS = PAPER_AGENTS
DEMO_TASKS = ("collect_wood", "collect_dirt")
DEMO_EPISODES = 2
DEMO_STEPS = 200
DEMO_SIZE = SERVING.size
REFERENCE_WHAT = {"task": "what GROOT is shown of {task}",
                  "bias": "free walking and turning, the unconditioned clip GROOT's guidance is measured against"}


def _duration(seconds: float) -> str:
    """``45 s`` or ``3 min 20 s``."""
    s = int(round(seconds))
    return f"{s} s" if s < 60 else f"{s // 60} min {s % 60:02d} s"


def ensure_demo(db: Database, config: Mapping[str, Any], echo: Callable[[str], None] = lambda m: None,
                workers: Optional[int] = None) -> str:
    """Make the demo rollouts if the instance has no videos at all; returns a one-line summary."""
    import time
    from dataclasses import replace

    from ..config import references_dir
    from ..store.catalog import count_videos
    from ..agents.references import BIAS, References
    from ..agents.registry import resolve_agents
    from .execute import Progress, plan_rollout, run_plan

    if count_videos(db) > 0:
        return "videos present: no demo needed"
    specs = resolve_agents(db, list(DEMO_AGENTS))
    workers = workers or max(1, min(2, os.cpu_count() or 1))
    echo(f"making demo rollouts: {', '.join(DEMO_AGENTS)} x {', '.join(DEMO_TASKS)} x {DEMO_EPISODES} episodes of "
         f"{DEMO_STEPS} steps ({DEMO_SIZE[0]}x{DEMO_SIZE[1]}, {workers} workers) ...")
    plan = plan_rollout(db, specs, list(DEMO_TASKS), DEMO_EPISODES, DEMO_STEPS, seed=0, size=DEMO_SIZE)
    refs = References(references_dir(config))
    missing = [key for key in dict.fromkeys([*DEMO_TASKS, BIAS, *plan.references()]) if not refs.exists(key)]
    for i, key in enumerate(missing, 1):  # the plan's references, one line each, so that the wait is explained
        t0 = time.perf_counter()
        refs.ensure(key)
        what = (REFERENCE_WHAT[BIAS] if key == BIAS else REFERENCE_WHAT["task"].format(task=key))
        echo(f"  [{i}/{len(missing)}] reference video {key} ({what}): {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    count = {"done": 0, "todo": 0}

    def progress(p: Progress) -> None:
        n, video = p
        if n == 0 and video is not None:
            count["todo"] = video["todo"]
            echo(f"  filming {count['todo']} videos; the first ones load the models (can take a minute)")
            return
        count["done"] += n
        elapsed = time.perf_counter() - t0
        left = elapsed / count["done"] * (count["todo"] - count["done"]) if count["done"] else 0.0
        eta = f", about {_duration(left)} left" if count["done"] < count["todo"] else ""
        echo(f"  [{count['done']}/{count['todo']}] {video['agent']} on {video['task']}, episode {video['episode']}: "
             f"level {video['level']} ({_duration(elapsed)} so far{eta})")

    # the summary's time is the filming's, as the progress lines' is (the references had lines of their own)
    summary = run_plan(replace(plan, started=t0), db, config["VIDEO_DIR"], refs, workers, progress=progress)
    return summary.text()


def start_worker(instance: str | Path, poll_s: float = 2.0) -> subprocess.Popen:
    """``evalapp worker`` as a child process that exits when this process does (it watches its parent)."""
    cmd = [sys.executable, "-m", "evalapp.cli", "--instance", str(instance), "worker", "--poll", str(poll_s),
           "--parent-pid", str(os.getpid())]
    return subprocess.Popen(cmd, env={**os.environ, "EVALAPP_INSTANCE": str(instance)})


def stop_worker(proc: Optional[subprocess.Popen], timeout: float = 10.0) -> None:
    if proc is None or proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
