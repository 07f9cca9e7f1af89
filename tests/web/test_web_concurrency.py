"""Concurrent annotators through the real app: nothing lost, nothing doubled; also when the server is killed."""
from __future__ import annotations

import http.client
import json
import os
import signal
import socket
import threading
import time
from pathlib import Path

import pytest
from sqlalchemy import func, select

from evalapp.store.models import Assignment, Judgment
from tests.helpers.arena import bearer, signed_in
from tests.helpers.server import free_port, start_server, stop_server

THREADS, PER_THREAD = 8, 200


def test_8_threads_x_200_judgments_keep_all_1600(empty_arena, video_pool):
    # 4 agents x 3 tasks x 4 videos: 3 x 6 x 16 = 288 distinct pairs per annotator (>= 200 needed)
    empty_arena.add_videos(video_pool, agents=("GROOT", "VPT(bc)", "STEVE-1", "random"),
                           tasks=("collect_wood", "build_snow_golems", "combat_enemies"), per=4)
    app = empty_arena.app
    clients = []
    for i in range(THREADS):
        _, token = empty_arena.annotator(f"ann{i}")
        if i % 2:  # half sign in with the cookie (CSRF header), half use Bearer tokens
            c = signed_in(app, token)
            clients.append((c, {"X-CSRFToken": c.csrf}))
        else:
            clients.append((app.test_client(), bearer(token)))

    errors, created, repeated = [], [0] * THREADS, [0] * THREADS
    start = threading.Barrier(THREADS)

    def annotate(i):
        c, headers = clients[i]
        start.wait()
        try:
            for n in range(PER_THREAD):
                pair = c.get("/api/next", headers=headers).get_json()
                if pair.get("assignment") is None:
                    errors.append((i, n, "ran out of pairs", pair))
                    return
                body = {"assignment": pair["assignment"], "outcome": ("left", "right")[n % 2]}
                r = c.post("/api/judgments", json=body, headers=headers)
                if r.status_code != 201:
                    errors.append((i, n, r.status_code, r.get_json()))
                    return
                created[i] += 1
                if n % 10 == 0:  # a retry of the same answer stores nothing new
                    r2 = c.post("/api/judgments", json=body, headers=headers)
                    if r2.status_code != 200 or r2.get_json()["judgment"]["id"] != r.get_json()["judgment"]["id"]:
                        errors.append((i, n, "repeat", r2.status_code))
                    repeated[i] += 1
        except Exception as e:  # noqa: BLE001 - report, do not hang the barrier
            errors.append((i, "exception", repr(e)))

    threads = [threading.Thread(target=annotate, args=(i,)) for i in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=170)
    assert not errors, errors[:5]
    assert sum(created) == THREADS * PER_THREAD

    with empty_arena.db.session() as s:
        assert s.scalar(select(func.count(Judgment.id))) == THREADS * PER_THREAD
        assert s.scalar(select(func.count(func.distinct(Judgment.assignment_id)))) == THREADS * PER_THREAD
        per_annotator = dict(s.execute(select(Judgment.annotator_id, func.count()).group_by(Judgment.annotator_id)).all())
        assert sorted(per_annotator.values()) == [PER_THREAD] * THREADS
        # each annotator's pairs are distinct (in either order)
        pairs = s.execute(select(Assignment.annotator_id, Assignment.left_video_id, Assignment.right_video_id)).all()
        keys = [(a, frozenset((lv, rv))) for a, lv, rv in pairs]
        assert len(keys) == len(set(keys)) == THREADS * PER_THREAD


KILL_CLIENTS, KILL_TOTAL = 4, 200


class Client:
    """One annotator's keep-alive HTTP connection (Bearer token) to the real server, reconnecting after a refusal."""

    def __init__(self, port: int, token: str):
        self.port, self.headers = port, {**bearer(token), "Content-Type": "application/json"}
        self.conn = None

    def call(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        if self.conn is None:
            self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
        try:
            self.conn.request(method, path, body=None if body is None else json.dumps(body), headers=self.headers)
            r = self.conn.getresponse()
            return r.status, json.loads(r.read() or b"{}")
        except (OSError, http.client.HTTPException):
            self.conn.close()
            self.conn = None
            raise


@pytest.mark.slow
def test_kill_9_midway_keeps_every_201_and_duplicates_none(empty_arena, video_pool, tmp_path):
    """`evalapp serve` on the test's database (a SQLite file, or PostgreSQL), 4 client threads making 200 judgments
    in all; the server is killed with SIGKILL after the 100th 201 and started again. A POST whose answer was lost is sent again (the same
    assignment): it is 201 if the kill came before the commit, 200 with the stored judgment if after."""
    empty_arena.add_videos(video_pool, agents=("GROOT", "VPT(bc)", "STEVE-1", "random"),
                           tasks=("collect_wood", "build_snow_golems"), per=4)  # 96 pairs per annotator >= 50
    tokens = [empty_arena.annotator(f"kill{i}")[1] for i in range(KILL_CLIENTS)]
    folder, port, log = Path(empty_arena.app.config["INSTANCE"]), free_port(), tmp_path / "serve.log"
    lock, created, stored, errors, lost = threading.Lock(), {}, {}, [], [0]
    per_client = KILL_TOTAL // KILL_CLIENTS

    def annotate(i: int) -> None:
        c, done, assignment, deadline = Client(port, tokens[i]), 0, None, time.monotonic() + 240
        while done < per_client and time.monotonic() < deadline:
            try:
                if assignment is None:
                    status, pair = c.call("GET", "/api/next")
                    if status != 200 or pair.get("assignment") is None:
                        errors.append((i, "next", status, pair))
                        return
                    assignment = pair["assignment"]
                status, body = c.call("POST", "/api/judgments", {"assignment": assignment, "outcome": "left"})
            except (OSError, http.client.HTTPException):
                with lock:
                    lost[0] += 1
                time.sleep(0.05)  # the server is down: try again (the same assignment, if one was served)
                continue
            if status not in (200, 201):
                errors.append((i, "post", status, body))
                return
            with lock:
                (created if status == 201 else stored)[assignment] = body["judgment"]["id"]
            done, assignment = done + 1, None
        if done < per_client:
            errors.append((i, "gave up", done))

    server = start_server(folder, port, log, database_url=empty_arena.db.url)
    threads = [threading.Thread(target=annotate, args=(i,)) for i in range(KILL_CLIENTS)]
    try:
        for t in threads:
            t.start()
        while len(created) < KILL_TOTAL // 2 and any(t.is_alive() for t in threads):
            time.sleep(0.005)
        os.kill(server.pid, signal.SIGKILL)
        server.wait(timeout=30)
        killed_at = len(created)
        server = start_server(folder, port, log, database_url=empty_arena.db.url)
        for t in threads:
            t.join(timeout=300)
    finally:
        stop_server(server)
    print(f"killed after {killed_at} judgments answered 201; {lost[0]} requests met the dead server; "
          f"{len(stored)} POSTs whose answer was lost were stored before the kill (answered 200 on the retry)")
    assert not errors, errors[:5]
    assert killed_at < KILL_TOTAL, "the kill came after the last judgment"
    assert lost[0] > 0, "no request met the dead server: the kill did not fall mid-run"
    assert not set(created) & set(stored)
    assert len(created) + len(stored) == KILL_TOTAL

    with empty_arena.db.session() as s:
        rows = s.execute(select(Judgment.assignment_id, Judgment.id)).all()
    kept = dict(rows)
    assert len(rows) == len(kept) == KILL_TOTAL  # one judgment per assignment: none duplicated
    for assignment, judgment in {**created, **stored}.items():  # every 201 (and every 200 after a lost answer)
        assert kept.get(assignment) == judgment, (assignment, judgment)


@pytest.mark.slow
def test_waitress_refuses_a_100_mb_body_from_its_headers(empty_arena, tmp_path):
    """Under `evalapp serve`, a Content-Length above the largest body any route takes is answered 413 without the
    body being sent at all (waitress reads a whole body before the app sees it, so this is where it must stop)."""
    folder, port = Path(empty_arena.app.config["INSTANCE"]), free_port()
    server = start_server(folder, port, tmp_path / "serve.log", database_url=empty_arena.db.url)
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
            sock.sendall(b"POST /admin/gold HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 100000000\r\n"
                         b"Content-Type: multipart/form-data; boundary=x\r\n\r\n--x\r\n")
            answer = sock.recv(4096).decode("latin-1")
    finally:
        stop_server(server)
    assert answer.startswith("HTTP/1.1 413"), answer[:200]
