"""A static file's latency while one player's script long-polls frames far ahead (issue 35, item 5).

The app runs in its own process under waitress with `evalapp serve`'s 8 threads, thread shares and process settings. One player (admin, Bearer token)
starts an episode of collect_wood; then ``--attackers`` threads each loop ``GET /api/play/<sid>/frame?after=
999999999`` on a keep-alive connection of their own, while this process times ``GET /static/app.css`` (a fresh
connection each, ``--requests`` of them). Four phases, each timed the same way: idle (no episode), one page-like
poller (the world stepping), the same attackers looping on ``GET /api/play/<sid>`` (a route that never waits: what
any flood costs), and the attack. Target: the static file's p50 under attack within 2x its idle p50.

    .venv/bin/python benchmarks/play_longpoll.py
    .venv/bin/python benchmarks/play_longpoll.py --attackers 16 --requests 200 --size 320x180
"""
from __future__ import annotations

import argparse
import http.client
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

from _loopback import free_port, start_server, stop_server
from _stats import pct

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def serve(instance: str, port: int, size: str) -> None:
    from waitress import serve as waitress_serve

    from evalapp import create_app
    from evalapp.cli.serving import tune_for_serving
    from evalapp.cli.thread_share import FairDispatcher

    app = create_app({"INSTANCE": instance, "PLAY_SIZE": size, "PLAY_STEPS": 1_000_000})
    tune_for_serving()  # as `evalapp serve` does: the GIL switch interval, the start-up objects frozen
    waitress_serve(app, host="127.0.0.1", port=port, threads=8, ident="", _dispatcher=FairDispatcher(8))


def prepare(instance: Path) -> str:
    from evalapp import create_app
    from evalapp.store.annotators import create_annotator
    from evalapp.store.setup import init_db

    app = create_app({"INSTANCE": str(instance)})
    init_db(app.extensions["evalapp.db"])
    return create_annotator(app.extensions["evalapp.db"], "player", is_admin=True)[1]


def static_times(port: int, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        c.request("GET", "/static/app.css")
        c.getresponse().read()
        c.close()
        out.append((time.perf_counter() - t0) * 1000)
        time.sleep(0.01)
    return out


def poller(port: int, headers: dict, sid: str, tab: str, after: str, stop: threading.Event, count: list) -> None:
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    step = -1
    while not stop.is_set():
        path = f"/api/play/{sid}" if after == "state" else f"/api/play/{sid}/frame?tab={tab}&after={after or step}"
        c.request("GET", path, headers=headers)
        r = c.getresponse()
        r.read()
        count[0] += 1
        if not after and r.status == 200:
            step = json.loads(r.getheader("X-Play"))["step"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--attackers", type=int, default=16)
    ap.add_argument("--requests", type=int, default=150, help="static requests timed per phase")
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--serve", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve:
        serve(args.serve[0], int(args.serve[1]), args.serve[2])
        return 0
    with tempfile.TemporaryDirectory(prefix="evalapp-longpoll-") as tmp:
        token = prepare(Path(tmp))
        port = free_port()
        server = start_server([sys.executable, __file__, "--serve", tmp, str(port), args.size], port,
                              "/static/app.css", timeout=60)
        if server is None:
            raise SystemExit("the server did not start")
        headers = {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
        phases = {}
        try:
            static_times(port, 20)  # warm
            phases["idle"] = static_times(port, args.requests)
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            c.request("POST", "/api/play/start", json.dumps({"task": "collect_wood"}), headers)
            s = json.loads(c.getresponse().read())
            for name, pollers, after in (("one page polling", 1, ""),
                                         (f"{args.attackers} loops on GET /api/play/<sid> (a flood)",
                                          args.attackers, "state"),
                                         (f"{args.attackers} polls after=999999999", args.attackers, "999999999")):
                stop, count = threading.Event(), [0]
                ts = [threading.Thread(target=poller, args=(port, headers, s["session"], s["tab"], after, stop, count),
                                       daemon=True) for _ in range(pollers)]
                for t in ts:
                    t.start()
                time.sleep(1.0)
                t0, n0 = time.perf_counter(), count[0]
                phases[name] = static_times(port, args.requests)
                rate = (count[0] - n0) / (time.perf_counter() - t0)
                stop.set()
                for t in ts:
                    t.join(timeout=5)
                phases[name + f" ({rate:.0f} frame answers/s)"] = phases.pop(name)
        finally:
            stop_server(server)
    idle = pct(phases["idle"], 50)
    print(f"\nstatic file latency on loopback ({args.size}, waitress 8 threads, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f})")
    print(f"{'phase':<58} {'p50 ms':>7} {'p95 ms':>7} {'p50 / idle':>10}")
    for name, xs in phases.items():
        print(f"{name:<58} {pct(xs, 50):7.2f} {pct(xs, 95):7.2f} {pct(xs, 50) / idle:10.2f}")
    polling, flood, attack = (pct(xs, 50) for xs in list(phases.values())[1:])
    met = attack <= 2 * idle
    print(f"target: p50 under attack within 2x idle: {'met' if met else 'NOT met'} ({attack / idle:.2f}x; "
          f"{attack / polling:.2f}x the one-page phase, where the world steps as under attack; "
          f"{attack / flood:.2f}x the same clients flooding a route that never waits)")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
