"""Rollouts on a real local Ray (started here with ``ray.init(num_cpus=2)``): the same videos as the local backend,
and exactly the expected set when a Ray worker is killed mid-episode (its unit reruns)."""
from __future__ import annotations

import os
import signal
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import ray

from tests.helpers.rollout import SIZE, rollout_rows, store_files

AGENTS = ("scripted", "random")
TASKS = ("collect_wood", "run_and_explore")
EPISODES = 2


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
    yield ray
    ray.shutdown()


def _rollout(inst, backend: str, steps: int):
    from evalapp.agents.registry import resolve_agents
    from evalapp.rollout.execute import run_rollout
    from evalapp.media.writer import parse_size

    return run_rollout(inst.db, inst.video_dir, inst.folder / "references", resolve_agents(inst.db, list(AGENTS)),
                       list(TASKS), EPISODES, steps, seed=3, size=parse_size(SIZE), backend=backend)


def _videos(db) -> Counter:
    return Counter((r["agent"], r["task"], r["seed"], r["episode"], r["sha"]) for r in rollout_rows(db))


def _film_task_pids() -> list[int]:
    """The processes running a rollout unit for Ray now (Ray titles a worker ``ray::<function>`` while it runs one)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if (entry / "cmdline").read_bytes().startswith(b"ray::_film_task"):
                    pids.append(int(entry.name))
            except OSError:
                pass
    return pids


@pytest.mark.slow
def test_ray_makes_the_same_videos_as_local(local_ray, make_instance, tmp_path):
    here, there = make_instance(tmp_path / "local"), make_instance(tmp_path / "ray")
    local = _rollout(here, "local", 40)
    on_ray = _rollout(there, "ray", 40)
    assert len(local.made) == len(on_ray.made) == len(AGENTS) * len(TASKS) * EPISODES
    assert _videos(there.db) == _videos(here.db)  # same agent/task/seed/episode, same bytes (sha256)
    assert store_files(there.video_dir) == store_files(here.video_dir)
    assert not list((there.video_dir / ".tmp").glob("*.mp4"))


@pytest.mark.slow
def test_a_killed_ray_worker_reruns_its_episode_and_registers_once(local_ray, make_instance, tmp_path):
    expected_inst, inst = make_instance(tmp_path / "local"), make_instance(tmp_path / "ray")
    steps = 160  # long enough that an episode is still running when it is killed
    _rollout(expected_inst, "local", steps)
    killed: list[int] = []

    def kill_one() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            pids = _film_task_pids()
            if pids:
                time.sleep(0.5)  # into the episode
                try:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                except ProcessLookupError:
                    continue
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one)
    killer.start()
    summary = _rollout(inst, "ray", steps)
    killer.join()
    assert killed, "no Ray worker was running a unit to kill"
    videos = _videos(inst.db)
    assert videos == _videos(expected_inst.db)
    assert max(videos.values()) == 1 and len(summary.made) == len(AGENTS) * len(TASKS) * EPISODES


@pytest.mark.slow
def test_the_jobs_worker_runs_a_job_on_ray(local_ray, make_instance):
    from evalapp.rollout.jobs import create_job, get_job, run_worker

    inst = make_instance()
    job = create_job(inst.db, {"agents": "scripted", "tasks": "collect_wood", "episodes": 2, "steps": 20})
    assert run_worker(inst.db, inst.video_dir, inst.folder / "references", once=True, backend="ray") == 1
    done = get_job(inst.db, job)
    assert done["status"] == "done", done
    assert sorted((r["agent"], r["episode"]) for r in rollout_rows(inst.db)) == [("scripted", 0), ("scripted", 1)]


@pytest.mark.slow
def test_on_ray_an_agent_that_fails_an_episode_fails_only_that_episode(local_ray, make_instance, tmp_path):
    from evalapp.agents.registry import make_spec, resolve_agents, save_agent
    from evalapp.rollout.execute import run_rollout
    from evalapp.media.writer import parse_size

    inst = make_instance(tmp_path / "ray")
    root = Path(__file__).resolve().parents[2]
    save_agent(inst.db, make_spec("badkey", "python", {"entry": "tests.rollout.agents.tiny_torch:make_bad",
                                                       "reference": False}, base_dir=root))
    summary = run_rollout(inst.db, inst.video_dir, inst.folder / "references",
                          resolve_agents(inst.db, ["badkey", "noop"]), ["collect_dirt"], 1, 20, seed=3,
                          size=parse_size(SIZE), backend="ray")
    assert [m["agent"] for m in summary.made] == ["noop"]
    assert [f["agent"] for f in summary.failed] == ["badkey"]
    assert "step 3: unknown action key 'jumpp'" in summary.failed[0]["error"]
    assert [r["agent"] for r in rollout_rows(inst.db)] == ["noop"]
    assert store_files(inst.video_dir) == {r["path"] for r in rollout_rows(inst.db)}
