"""One study served by 4 real `evalapp serve` processes at once, each request of each annotator sent to a random one.

The serving state that decides a pair lives in the database (evalapp.arena.serving), so: no annotator is served a
pair twice, left/right per agent pair stays within 1 over the whole study, two concurrent first requests of one
annotator to two processes get the same pair, and every queue fill of the active scheduler in any process is the
one a single process builds from the same judgments (each process logs its fills: EVALAPP_LOG_LEVEL=INFO).
"""
from __future__ import annotations

import http.client
import json
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
from sqlalchemy import select

from evalapp.store.models import Assignment, GoldPair, Judgment, Video
from tests.helpers.server import CHECKOUT, free_port, start_server, stop_server

AGENTS = ("GROOT", "VPT(bc)", "STEVE-1", "random", "scripted")
TASKS = ("collect_wood", "build_snow_golems", "combat_enemies")
PROCESSES, ANNOTATORS, PER_ANNOTATOR = 4, 20, 10
FILL = re.compile(r"scheduler active study (\d+) fill after (\d+) judgments \(last id (\d+)\): (.*)$")


def _call(port: int, method: str, path: str, token: str, body: dict | None = None) -> tuple[int, dict]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        headers = {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
        conn.request(method, path, body=None if body is None else json.dumps(body), headers=headers)
        r = conn.getresponse()
        return r.status, json.loads(r.read() or b"{}")
    finally:
        conn.close()


def _replayed_fill(db, study_id: int, last_id: int) -> tuple[int, list]:
    """(judgments fed, queue) of the active scheduler in one fresh process, fed the study's judgments up to
    ``last_id``."""
    from evalapp.arena.cache import ServingCache
    from evalapp.arena.candidates import candidates
    from evalapp.arena.pairs import PairContext
    from evalapp.arena.schedulers import get_scheduler
    from evalapp.store import judging as sql
    from evalapp.store.studies import study_by_name

    with sql.reader(db) as conn:
        cands = candidates(ServingCache(), conn, study_by_name(conn, "default"))
    rows = [r for r in sql.history(db, study_id, 0) if r.id <= last_id]
    sched = get_scheduler("active")
    mem = sched.new_memory()
    ctx = PairContext(study_id, 0, cands.videos, set(), random.Random(0), memory=mem, load_history=lambda _a: rows)
    sched.warm(ctx)
    sched.fill(study_id, mem)
    return len(mem.history), [list(q) for q in mem.queue]


@pytest.mark.slow
def test_four_processes_share_one_scheduler(empty_arena, video_pool, tmp_path, monkeypatch):
    empty_arena.add_videos(video_pool, agents=AGENTS, tasks=TASKS, per=4)
    db = empty_arena.db
    with db.write() as s:  # a few gold pairs: first videos of the first two agents per task
        for task in TASKS:
            s.add(GoldPair(video_a_id=empty_arena.videos[(AGENTS[0], task)][0],
                           video_b_id=empty_arena.videos[(AGENTS[1], task)][0], expected="a"))
    empty_arena.set_study(scheduler="active", repeat_fraction=0.1, gold_fraction=0.05)
    tokens = [empty_arena.annotator(f"ann{i:02d}")[1] for i in range(ANNOTATORS)]
    folder = empty_arena.video_dir.parent
    monkeypatch.setenv("EVALAPP_LOG_LEVEL", "INFO")
    ports = [free_port() for _ in range(PROCESSES)]
    logs = [tmp_path / f"server{k}.log" for k in range(PROCESSES)]
    servers = []
    try:
        starters = [threading.Thread(target=lambda p=p, lg=lg: servers.append(start_server(folder, p, lg, database_url=db.url)))
                    for p, lg in zip(ports, logs)]
        for t in starters:
            t.start()
        for t in starters:
            t.join()
        assert len(servers) == PROCESSES, [lg.read_text()[-500:] for lg in logs]

        errors, first_pairs = [], {}

        def annotate(i: int) -> None:
            rng = random.Random(i)
            token = tokens[i]
            try:
                # two concurrent first requests to two processes: one pair, served to both
                got = []
                a, b = rng.sample(ports, 2)
                both = [threading.Thread(target=lambda p=p: got.append(_call(p, "GET", "/api/next", token)))
                        for p in (a, b)]
                for t in both:
                    t.start()
                for t in both:
                    t.join()
                first_pairs[i] = [g[1].get("assignment") for g in got]
                for n in range(PER_ANNOTATOR):
                    status, pair = _call(rng.choice(ports), "GET", "/api/next", token)
                    if status != 200 or pair.get("assignment") is None:
                        errors.append((i, n, status, pair))
                        return
                    body = {"assignment": pair["assignment"], "outcome": rng.choice(("left", "right")),
                            "watched_ms": {"left": 1500, "right": 1500}}
                    status, got_j = _call(rng.choice(ports), "POST", "/api/judgments", token, body)
                    if status != 201:
                        errors.append((i, n, status, got_j))
                        return
            except Exception as e:  # noqa: BLE001 - reported below
                errors.append((i, repr(e)))

        workers = [threading.Thread(target=annotate, args=(i,)) for i in range(ANNOTATORS)]
        for t in workers:
            t.start()
        for t in workers:
            t.join()
    finally:
        for proc in servers:
            stop_server(proc)
    assert not errors, errors[:5]
    assert all(len(set(v)) == 1 for v in first_pairs.values()), first_pairs

    with db.session() as s:
        agent_of = dict(s.execute(select(Video.id, Video.agent_id)).all())
        rows = s.execute(select(Assignment.annotator_id, Assignment.left_video_id, Assignment.right_video_id,
                                Assignment.repeat_of_id)).all()
        judged = s.scalar(select(Judgment.id).order_by(Judgment.id.desc()).limit(1))
    assert len(rows) == ANNOTATORS * PER_ANNOTATOR and judged is not None
    fresh = [r for r in rows if r.repeat_of_id is None]
    repeats = [r for r in rows if r.repeat_of_id is not None]
    # no annotator is served a pair twice (a repeat is the deliberate exception: each original at most once each)
    per_annotator = Counter((r.annotator_id, frozenset((r.left_video_id, r.right_video_id))) for r in fresh)
    assert max(per_annotator.values()) == 1
    assert max(Counter((r.annotator_id, r.repeat_of_id) for r in repeats).values(), default=1) == 1
    # left/right per agent pair within 1 over the whole study, whichever process chose the sides
    sides = Counter((agent_of[r.left_video_id], agent_of[r.right_video_id]) for r in fresh)
    worst = max(abs(sides[(x, y)] - sides[(y, x)]) for x, y in sides)
    assert worst <= 1, sides
    # every queue fill of every process is the one a single process makes from the same judgments
    fills = [FILL.search(line) for lg in logs for line in lg.read_text().splitlines()]
    fills = [m for m in fills if m]
    assert len(fills) >= 10, "the processes logged too few fills to compare"
    study_id = int(fills[0].group(1))
    mismatched = []
    for m in fills:
        fed, queue = _replayed_fill(db, study_id, int(m.group(3)))
        if fed != int(m.group(2)) or queue != json.loads(m.group(4)):
            mismatched.append((m.group(2), m.group(3), m.group(4), fed, queue))
    assert not mismatched, [(m[0], m[1], json.loads(m[2]), m[3], m[4]) for m in mismatched[:3]]


def _children(pid: int) -> set[int]:
    found = set()
    for task in (Path("/proc") / str(pid) / "task").iterdir():
        found |= {int(c) for c in (task / "children").read_text().split()}
    return found


@pytest.mark.slow
def test_serve_processes_keeps_n_children_and_ends_them(make_instance, tmp_path):
    """`evalapp serve --processes 2`: both answer on one port, a dead child is replaced, SIGTERM ends them all."""
    inst = make_instance()
    port = free_port()
    env = {**os.environ, "EVALAPP_INSTANCE": str(inst.folder), "PYTHONPATH": str(CHECKOUT)}
    log = open(tmp_path / "serve.log", "wb")
    parent = subprocess.Popen([sys.executable, "-m", "evalapp.cli", "serve", "--port", str(port), "--processes", "2"],
                              env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (tmp_path / "serve.log").read_text().count("serving on") < 2:
            time.sleep(0.2)
        kids = _children(parent.pid)
        assert len(kids) == 2, (tmp_path / "serve.log").read_text()
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        conn.request("GET", "/static/app.css")
        assert conn.getresponse().status == 200
        victim = sorted(kids)[0]
        os.kill(victim, signal.SIGKILL)
        while time.monotonic() < deadline and (victim in _children(parent.pid) or len(_children(parent.pid)) < 2):
            time.sleep(0.2)
        now = _children(parent.pid)
        assert victim not in now and len(now) == 2
    finally:
        parent.send_signal(signal.SIGTERM)
        parent.wait(timeout=60)
        log.close()
    assert parent.returncode == 0
    assert not any(Path(f"/proc/{k}").exists() for k in now)


def test_serve_processes_on_a_taken_port_says_so(make_instance):
    from click.testing import CliRunner

    from evalapp.cli import main

    inst = make_instance()
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        result = CliRunner().invoke(main, ["--instance", str(inst.folder), "serve", "--port", str(port),
                                           "--processes", "2"])
    assert result.exit_code != 0
    assert f"cannot bind 127.0.0.1:{port}" in result.output and "Traceback" not in result.output
