"""The play routes' share of waitress's threads (evalapp.cli.thread_share), served by a real waitress on loopback.

The app here is a plain WSGI function so the timings are the dispatcher's: a play "frame" request holds its thread
for HOLD_S, as a long poll waits for the world's next step; any other path answers at once.
"""
from __future__ import annotations

import http.client
import threading
import time
from collections import Counter

from waitress.server import create_server
from waitress.task import ThreadedTaskDispatcher

from evalapp.cli.thread_share import ALL_PLAY, PER_EPISODE, FairDispatcher, play_buckets

HOLD_S = 0.6
THREADS = 4


class HoldingApp:
    """Counts the play requests running at once, per episode and in all."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.now: Counter[str] = Counter()
        self.peak: Counter[str] = Counter()

    def __call__(self, environ, start_response):
        path = environ["PATH_INFO"]
        if path.startswith("/api/play/"):
            sid = path.split("/")[3]
            with self.lock:
                for k in (sid, "all"):
                    self.now[k] += 1
                    self.peak[k] = max(self.peak[k], self.now[k])
            time.sleep(HOLD_S)
            with self.lock:
                for k in (sid, "all"):
                    self.now[k] -= 1
        start_response("200 OK", [("Content-Type", "text/plain"), ("Content-Length", "2")])
        return [b"ok"]


def serve(app, dispatcher):
    server = create_server(app, host="127.0.0.1", port=0, threads=THREADS, _dispatcher=dispatcher)
    t = threading.Thread(target=server.run, daemon=True)
    t.start()
    return server, t


def get(port: int, path: str, out: list | None = None) -> float:
    t0 = time.perf_counter()
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    c.request("GET", path)
    r = c.getresponse()
    body = r.read()
    c.close()
    if out is not None:
        out.append((r.status, body))
    return time.perf_counter() - t0


def attack_then_static(dispatcher, paths: list[str]) -> tuple[float, list, HoldingApp]:
    """Open every path in ``paths`` at once, then time a static request while they are held."""
    app = HoldingApp()
    server, t = serve(app, dispatcher)
    port = server.effective_port
    try:
        answers: list = []
        polls = [threading.Thread(target=get, args=(port, p, answers)) for p in paths]
        for p in polls:
            p.start()
        time.sleep(0.15)  # the polls reach the server first
        static_s = get(port, "/static/app.css")
        for p in polls:
            p.join(timeout=30)
        return static_s, answers, app
    finally:
        server.close()
        dispatcher.shutdown()


def test_play_buckets_name_the_episode_and_the_play_share():
    assert play_buckets("/static/app.css", 4) == ()
    assert play_buckets("/api/next", 4) == ()
    assert play_buckets("/api/play/start", 4) == ((ALL_PLAY, 4),)
    assert play_buckets("/api/play/mine", 4) == ((ALL_PLAY, 4),)
    assert play_buckets("/api/play/abc/frame", 4) == ((ALL_PLAY, 4), ("episode:abc", PER_EPISODE))
    assert play_buckets("/api/play/abc", 4) == play_buckets("/api/play/abc/input", 4)


def test_one_episode_holding_every_thread_starves_a_static_file_without_the_share():
    # the control: waitress's own dispatcher, THREADS * 2 held requests of one episode
    dispatcher = ThreadedTaskDispatcher()
    dispatcher.set_thread_count(THREADS)
    static_s, answers, app = attack_then_static(dispatcher, ["/api/play/abc/frame"] * (THREADS * 2))
    assert static_s >= HOLD_S * 0.8
    assert app.peak["abc"] == THREADS


def test_a_static_file_finds_a_thread_while_one_episode_holds_many_requests():
    static_s, answers, app = attack_then_static(FairDispatcher(THREADS), ["/api/play/abc/frame"] * (THREADS * 2))
    assert static_s < HOLD_S / 2
    assert app.peak["abc"] == PER_EPISODE
    # every waiting request was served in its turn, none lost
    assert len(answers) == THREADS * 2 and all(a == (200, b"ok") for a in answers)


def test_all_play_requests_together_hold_at_most_half_the_threads():
    paths = [f"/api/play/{sid}/frame" for sid in ("a", "b", "c", "d") for _ in range(2)]
    static_s, answers, app = attack_then_static(FairDispatcher(THREADS), paths)
    assert static_s < HOLD_S / 2
    assert app.peak["all"] == THREADS // 2
    assert max(app.peak[s] for s in "abcd") <= PER_EPISODE
    assert len(answers) == len(paths) and all(a == (200, b"ok") for a in answers)


def test_other_episodes_are_not_queued_behind_a_waiting_one():
    # episode "abc" has PER_EPISODE running and more waiting; a request of another episode starts at once
    dispatcher = FairDispatcher(8)
    app = HoldingApp()
    server, t = serve(app, dispatcher)
    port = server.effective_port
    try:
        polls = [threading.Thread(target=get, args=(port, "/api/play/abc/frame")) for _ in range(6)]
        for p in polls:
            p.start()
        time.sleep(0.15)
        other_s = get(port, "/api/play/xyz/frame")
        assert other_s < HOLD_S * 1.6  # its own hold, not behind abc's 3 rounds
        for p in polls:
            p.join(timeout=30)
    finally:
        server.close()
        dispatcher.shutdown()


def test_shutdown_cancels_the_waiting_requests():
    dispatcher = FairDispatcher(2)

    class Waiting:
        requests = [type("R", (), {"path": "/api/play/abc/frame"})()]
        cancelled = False

        def service(self):
            time.sleep(0.2)

        def cancel(self):
            Waiting.cancelled = True

    for _ in range(3):  # share 1 of 2 threads: one runs, two wait
        dispatcher.add_task(Waiting())
    assert len(dispatcher._waiting) == 2
    dispatcher.shutdown(cancel_pending=True, timeout=2)
    assert Waiting.cancelled and not dispatcher._waiting
