"""Researchers' own agents in rollouts: a python agent (a small torch policy, tests/rollout/agents/tiny_torch.py) and
the same agent served by `evalapp agent-serve` in a subprocess as a remote agent. Real SQLite files, real H.264
files decoded by PyAV, a real HTTP server killed with SIGKILL."""
from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import requests

from tests.helpers.arena import CSRF_META
from tests.helpers.rollout import SIZE, assert_h264, evalapp, make_clip, rollout_rows, run_worker_once, store_files

ROOT = Path(__file__).resolve().parents[2]
TINY = "tests.rollout.agents.tiny_torch"
STEPS = 30


def _refs(folder: Path, tmp_path: Path, *tasks: str) -> None:
    """Small imported reference videos, so no test waits for the expert to film one."""
    for task in tasks:
        clip = make_clip(tmp_path / f"{task}-ref.mp4", frames=20, seed=len(task))
        r = evalapp(folder, "references", "import", str(clip), "--task", task)
        assert r.exit_code == 0, r.output


def _add(folder: Path, *args: str):
    r = evalapp(folder, "agents", "add", *args)
    return r


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """`evalapp agent-serve ENTRY --port P` in a subprocess, ready when GET / answers."""

    def __init__(self, entry: str, *options: str):
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        exe = str(Path(sys.executable).with_name("evalapp"))
        opts = [a for o in options for a in ("--option", o)]
        self.proc = subprocess.Popen([exe, "agent-serve", entry, "--port", str(self.port), *opts], cwd=ROOT,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, self.proc.stdout.read().decode()
            try:
                self.hello = requests.get(self.url + "/", timeout=1).json()
                return
            except requests.ConnectionError:
                time.sleep(0.2)
        raise AssertionError("agent-serve did not answer within 120 s")

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout=10)


@pytest.fixture
def server_factory():
    made: list[Server] = []

    def start(entry: str, *options: str) -> Server:
        made.append(Server(entry, *options))
        return made[-1]
    yield start
    for s in made:
        s.kill()


def test_agents_add_stores_python_and_remote_settings_and_refuses_bad_ones(inst):
    folder, db = inst
    r = _add(folder, "tiny", "--kind", "python", "--entry", f"{TINY}:make", "--option", "hidden=8",
             "--option", "seed=3", "--set", "reference=false")
    assert r.exit_code == 0, r.output
    from evalapp.agents.registry import get_agent

    spec = get_agent(db, "tiny")
    assert (spec.kind, spec.settings["entry"], spec.settings["options"]) == ("python", f"{TINY}:make",
                                                                             {"hidden": 8, "seed": 3})
    assert spec.settings["path"] == str(Path.cwd().resolve()) and spec.settings["reference"] is False
    r = _add(folder, "far", "--kind", "remote", "--url", "http://127.0.0.1:8765/", "--set", "timeout=2.5",
             "--set", "frame=raw")
    assert r.exit_code == 0, r.output
    far = get_agent(db, "far").settings
    assert (far["url"], far["timeout"], far["retries"], far["frame"]) == ("http://127.0.0.1:8765", 2.5, 2, "raw")

    bad = [(["x1", "--kind", "python", "--entry", "no_such_pkg.agent:make"], "cannot import no_such_pkg.agent"),
           (["x2", "--kind", "python", "--entry", f"{TINY}:nope"], "has no 'nope'"),
           (["x3", "--kind", "python", "--entry", "just-a-name"], "must look like package.module:factory"),
           (["x4", "--kind", "python"], "needs an entry"),
           (["x5", "--kind", "remote", "--url", "ftp://host:1"], "must look like http://host:port"),
           (["x6", "--kind", "remote"], "needs a url"),
           (["x7", "--kind", "remote", "--url", "http://h:1", "--set", "timeot=3"], "did you mean 'timeout'"),
           (["x8", "--kind", "remote", "--url", "http://h:1", "--set", "frame=jpeg"], "frame must be one of png, raw"),
           (["x9", "--kind", "python", "--entry", f"{TINY}:make", "--option", "novalue"], "expected KEY=VALUE")]
    for args, message in bad:
        r = _add(folder, *args)
        assert r.exit_code != 0 and message in r.output, (args, r.output)
        assert "Traceback" not in r.output
    from evalapp.store.catalog import agent_names

    assert not [n for n in agent_names(db) if n.startswith("x")]


def test_python_agent_makes_videos_with_levels_and_a_bad_one_fails_only_its_episodes(inst, tmp_path):
    folder, db = inst
    video_dir = folder / "videos"
    _refs(folder, tmp_path, "collect_dirt")
    assert _add(folder, "tiny", "--kind", "python", "--entry", f"{TINY}:make", "--option", "hidden=8").exit_code == 0
    assert _add(folder, "badkey", "--kind", "python", "--entry", f"{TINY}:make_bad", "--option", "step=4").exit_code == 0
    assert _add(folder, "badcam", "--kind", "python", "--entry", f"{TINY}:make_bad", "--option", "step=0",
                "--option", 'what="camera"').exit_code == 0
    args = ["rollout", "--agents", "tiny,badkey,badcam,noop", "--tasks", "collect_dirt", "--episodes", "2",
            "--steps", str(STEPS), "--size", SIZE, "--quiet"]
    r = evalapp(folder, *args)
    assert r.exit_code == 1, r.output
    assert "made 4 videos" in r.output and "4 episodes failed" in r.output
    assert re.search(r"agent 'badkey' on collect_dirt episode 0 \(world seed \d+\): step 4: unknown action key "
                     r"'jumpp'; did you mean 'jump'\?", r.output), r.output
    assert re.search(r"agent 'badcam' on collect_dirt episode 1 \(world seed \d+\): step 0: action key 'camera' must "
                     r"lie in \[-180, 180\] degrees", r.output), r.output
    rows = rollout_rows(db)
    assert sorted((v["agent"], v["episode"]) for v in rows) == [("noop", 0), ("noop", 1), ("tiny", 0), ("tiny", 1)]
    for v in rows:
        assert v["level"] is not None and v["success"] is not None and v["frames"] == STEPS
        assert_h264(video_dir / v["path"], STEPS)
    assert store_files(video_dir) == {v["path"] for v in rows}, "a failed episode left a file"
    assert not list((video_dir / ".tmp").glob("*")), "a failed episode left a temp file"
    # the agent object was made once in this process and given the reference video as frames at each reset
    from evalapp.agents.python_agent import _AGENTS

    tiny = next(a for a in _AGENTS.values() if type(a).__name__ == "TinyTorchAgent")
    assert tiny.resets == [("collect_dirt", (20, 90, 160, 3))] * 2
    # a rerun retries only what is missing: the failed episodes
    r = evalapp(folder, *args)
    assert "made 0 videos, skipped 4" in r.output and "4 episodes failed" in r.output


def test_a_batch_python_agent_loses_only_the_episode_it_got_wrong(inst):
    folder, db = inst
    r = _add(folder, "batched", "--kind", "python", "--entry", f"{TINY}:make_batch", "--option", "bad_index=1",
             "--batch", "2", "--set", "reference=false")
    assert r.exit_code == 0, r.output
    r = evalapp(folder, "rollout", "--agents", "batched", "--tasks", "collect_dirt", "--episodes", "2", "--steps",
                str(STEPS), "--size", SIZE, "--quiet")
    assert r.exit_code == 1 and "1 episode failed" in r.output, r.output
    assert "agent 'batched' on collect_dirt episode 1" in r.output and "step 2: action key 'camera' must be finite" \
        in r.output
    assert [(v["agent"], v["episode"], v["frames"]) for v in rollout_rows(db)] == [("batched", 0, STEPS)]


def test_python_agent_through_the_jobs_page_and_the_worker(app, tmp_path):
    from evalapp.agents.registry import make_spec, save_agent
    from evalapp.store.annotators import create_annotator

    db = app.extensions["evalapp.db"]
    for name, factory in (("tiny", "make"), ("badkey", "make_bad")):
        save_agent(db, make_spec(name, "python", {"entry": f"{TINY}:{factory}", "reference": False}, base_dir=ROOT))
    _, token = create_annotator(db, "boss", is_admin=True)
    c = app.test_client()
    assert c.get(f"/login/{token}").status_code == 302
    page = c.get("/admin/jobs").get_data(as_text=True)
    assert "tiny" in page and "badkey" in page  # offered on the form
    form = {"agents": ["tiny", "badkey", "noop"], "tasks": "collect_dirt", "episodes": "1", "steps": str(STEPS),
            "csrf_token": CSRF_META.search(page).group(1)}
    assert c.post("/admin/jobs", data=form).status_code == 303
    assert run_worker_once(app) == 1
    job = c.get("/admin/jobs.json").get_json()["jobs"][0]
    assert (job["status"], job["done"], job["total"]) == ("done", 3, 3), job
    assert job["error"].startswith("1 episode failed (rerun the job to retry them): agent 'badkey' on collect_dirt "
                                   "episode 0"), job["error"]
    assert "step 3: unknown action key 'jumpp'" in job["error"]
    rows = rollout_rows(db)
    assert sorted(v["agent"] for v in rows) == ["noop", "tiny"]
    assert all(v["level"] is not None and v["frames"] == STEPS for v in rows)
    assert "1 episode failed" in c.get("/admin/jobs").get_data(as_text=True)


def test_remote_agent_served_by_agent_serve_makes_videos_with_levels(inst, tmp_path, server_factory):
    folder, db = inst
    _refs(folder, tmp_path, "collect_dirt")
    server = server_factory(f"{TINY}:make", "hidden=8")
    assert server.hello == {"protocol": "skillforge-agent/1", "entry": f"{TINY}:make", "sessions": 0}
    for name, frame in (("far-png", "png"), ("far-raw", "raw")):
        r = _add(folder, name, "--kind", "remote", "--url", server.url, "--set", f"frame={frame}")
        assert r.exit_code == 0, r.output
    r = evalapp(folder, "rollout", "--agents", "far-png,far-raw", "--tasks", "collect_dirt", "--episodes", "1",
                "--steps", str(STEPS), "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    rows = rollout_rows(db)
    assert sorted(v["agent"] for v in rows) == ["far-png", "far-raw"]
    for v in rows:
        assert v["level"] is not None and v["frames"] == STEPS
        assert_h264(folder / "videos" / v["path"], STEPS)
    # the same policy, the same seed, the same world: a PNG frame and a raw one are the same pixels
    from evalapp.arena.trajectories import trajectory_of

    acts = [trajectory_of(db, v["id"]).actions for v in sorted(rows, key=lambda v: v["agent"])]
    assert len(acts[0]) == STEPS and acts[0] == acts[1]
    assert requests.get(server.url + "/", timeout=5).json()["sessions"] == 0  # each episode closed its session


def test_killing_the_remote_server_mid_episode_fails_that_episode_and_keeps_the_others(inst, tmp_path,
                                                                                       server_factory):
    folder, db = inst
    video_dir = folder / "videos"
    signal_file = tmp_path / "under-way"
    server = server_factory(f"{TINY}:make", "signal_at=10", f'signal_file="{signal_file}"', "slow_s=0.2")
    assert _add(folder, "far", "--kind", "remote", "--url", server.url, "--set", "reference=false").exit_code == 0

    def kill_when_under_way() -> None:
        deadline = time.monotonic() + 300
        while not signal_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        server.kill()
    killer = threading.Thread(target=kill_when_under_way, daemon=True)
    killer.start()
    t0 = time.monotonic()
    r = evalapp(folder, "rollout", "--agents", "far,noop", "--tasks", "collect_dirt", "--episodes", "2",
                "--steps", str(STEPS), "--size", SIZE, "--quiet")
    killer.join(timeout=5)
    assert server.proc.returncode == -signal.SIGKILL
    assert r.exit_code == 1, r.output
    assert "made 2 videos" in r.output and "2 episodes failed" in r.output, r.output
    assert re.search(r"agent 'far' on collect_dirt episode 0 \(world seed \d+\): step 1[01]: http://127\.0\.0\.1:\d+: "
                     r"(connection refused|the connection was|the server closed)[^\n]*\(3 tries\)", r.output), r.output
    assert re.search(r"agent 'far' on collect_dirt episode 1 \(world seed \d+\): reset: http://127\.0\.0\.1:\d+: "
                     r"connection refused \(3 tries\)", r.output), r.output
    assert time.monotonic() - t0 < 240
    rows = rollout_rows(db)
    assert sorted((v["agent"], v["episode"]) for v in rows) == [("noop", 0), ("noop", 1)]
    assert store_files(video_dir) == {v["path"] for v in rows}, "half a video of the killed episode was kept"
    assert not list((video_dir / ".tmp").glob("*"))


def test_a_server_slower_than_the_timeout_fails_the_episode_after_bounded_retries(inst, server_factory):
    folder, db = inst
    server = server_factory(f"{TINY}:make", "signal_at=2", "slow_s=3")
    assert _add(folder, "slow", "--kind", "remote", "--url", server.url, "--set", "timeout=0.5", "--set", "retries=1",
                "--set", "reference=false").exit_code == 0
    t0 = time.monotonic()
    r = evalapp(folder, "rollout", "--agents", "slow", "--tasks", "collect_dirt", "--episodes", "1", "--steps", "10",
                "--size", SIZE, "--quiet")
    assert r.exit_code == 1
    assert re.search(r"step 2: http://127\.0\.0\.1:\d+: no answer within 0\.5 s \(2 tries\)", r.output), r.output
    assert time.monotonic() - t0 < 60 and rollout_rows(db) == []


def test_the_agent_server_answers_bad_requests_with_4xx_and_a_retried_step_with_the_same_action():
    import numpy as np

    from evalapp.agents.serve import create_agent_app
    from evalapp.agents.wire import encode_observation
    from evalapp.sim.env import make_env

    c = create_agent_app(f"{TINY}:make", {"hidden": 8}, str(ROOT)).test_client()
    assert c.post("/reset", data="not json", content_type="application/json").status_code == 400
    assert c.post("/reset", json={"task": 3}).get_json() == {"error": "reset needs the task id (a string)"}
    assert c.post("/reset", json={"task": "collect_dirt", "protocol": "other/9"}).status_code == 400
    r = c.post("/act", json={"session": "nope", "step": 0, "observation": {}})
    assert r.status_code == 404 and "no session 'nope'" in r.get_json()["error"]
    sid = c.post("/reset", json={"task": "collect_dirt", "reference": None}).get_json()["session"]
    env = make_env("collect_dirt", seed=1, render_size=(64, 36))
    obs, info = env.reset()
    body = {"session": sid, "step": 0, "observation": encode_observation(obs, "png"), "info": info}
    first = c.post("/act", json=body).get_json()["action"]
    again = c.post("/act", json=body).get_json()["action"]
    assert first == again and set(first) == {"forward", "jump", "attack", "left", "right", "camera"}
    nxt = c.post("/act", json={**body, "step": 1}).get_json()["action"]
    assert np.shape(nxt["camera"]) == (2,)
    broken = {**body, "step": 2, "observation": {**body["observation"], "pov": {"encoding": "raw", "shape": [36, 64, 3],
                                                                               "data": "AAAA"}}}
    r = c.post("/act", json=broken)
    assert r.status_code == 400 and "holds 3 bytes" in r.get_json()["error"]
    assert c.post("/close", json={"session": sid}).get_json() == {}
    assert c.get("/").get_json()["sessions"] == 0


def test_the_kind_table_is_the_one_list_of_kinds():
    import importlib

    import click

    from evalapp.agents.registry import KIND, KINDS, RUNNABLE, SETTINGS, make_spec
    from evalapp.cli.rollout import agents_add_cmd

    assert RUNNABLE == ("groot", "scripted", "random", "noop", "python", "remote") and KINDS[-2:] == ("imported",
                                                                                                       "human")
    kind_option = next(p for p in agents_add_cmd.params if p.name == "kind")
    assert isinstance(kind_option.type, click.Choice) and tuple(kind_option.type.choices) == RUNNABLE
    for name, kind in KIND.items():
        assert SETTINGS[name] is kind.settings
        if kind.policy is not None:
            module, attr = kind.policy.split(":")
            assert callable(getattr(importlib.import_module(module), attr)), name
    spec = make_spec("far", "remote", {"url": "http://127.0.0.1:9/"})
    assert (spec.batch, spec.runnable, spec.settings["url"]) == (1, True, "http://127.0.0.1:9")
    mine = make_spec("mine", "python", {"entry": f"{TINY}:make_batch", "batch": 4}, base_dir=ROOT)
    assert (mine.batch, mine.settings["path"], mine.settings["options"]) == (4, str(ROOT), {})
    assert make_spec("other", "python", {"entry": f"{TINY}:make"}).settings["options"] is not mine.settings["options"]


def test_a_python_agent_from_a_researchers_own_folder_by_a_settings_file(inst, tmp_path):
    folder, db = inst
    mine = tmp_path / "my-research"
    mine.mkdir()
    (mine / "walker_policy.py").write_text(
        "class Walker:\n"
        "    def __init__(self, turn):\n"
        "        self.turn = turn\n"
        "    def reset(self, task, reference):\n"
        "        self.task = task\n"
        "    def act(self, observation):\n"
        "        return {'forward': 1, 'camera': [0.0, self.turn]}\n"
        "def make(turn=0.0):\n"
        "    return Walker(turn)\n")
    (mine / "agents.toml").write_text('[[agents]]\nname = "walker"\nkind = "python"\nentry = "walker_policy:make"\n'
                                      'reference = false\noptions = { turn = 2.5 }\n')
    r = _add(folder, "--file", str(mine / "agents.toml"))
    assert r.exit_code == 0, r.output
    from evalapp.agents.registry import get_agent

    assert get_agent(db, "walker").settings["path"] == str(mine.resolve())  # the file's folder, not the cwd
    r = evalapp(folder, "rollout", "--agents", "walker", "--tasks", "collect_dirt", "--episodes", "1", "--steps", "10",
                "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    from evalapp.arena.trajectories import trajectory_of

    (row,) = rollout_rows(db)
    steps = trajectory_of(db, row["id"]).actions
    assert len(steps) == 10 and all(s.get("forward") == 1 and s["camera"] == [0.0, 2.5] for s in steps), steps[:2]
