"""/play on loopback: frames delivered per second and input-to-frame latency, for one and for several players.

The app runs in its own process under waitress (as `make run` serves it). Each simulated player starts an episode
of collect_wood (Bearer token, as scripts sign in), then for ``--seconds`` (after ``--warmup``) long-polls frames on
one keep-alive connection, as the page does, and posts input every 50 ms on another: W held on and off, the mouse
turning. Input-to-frame latency is the time from posting input ``seq`` to receiving the first frame whose ``X-Play``
state says a world step used it (``input_seq >= seq``): the wait for the next 20 Hz step, the step, its JPEG and
the transfer. Frames/s counts distinct steps received. Targets: 20 fps held, p95 < 100 ms for one player.

    .venv/bin/python benchmarks/play.py                        # 1 and 4 players, 10 s each, 640x360
    .venv/bin/python benchmarks/play.py --players 1 --seconds 5 --size 320x180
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
    """The server process: the real app on the benchmark's instance, served by waitress."""
    from waitress import serve as waitress_serve

    from evalapp import create_app

    app = create_app({"INSTANCE": instance, "PLAY_SIZE": size, "PLAY_STEPS": 1_000_000, "PLAY_MAX_SESSIONS": 16})
    waitress_serve(app, host="127.0.0.1", port=port, threads=16, ident="")


def prepare(instance: Path, players: int) -> list[str]:
    from evalapp import create_app
    from evalapp.store.annotators import create_annotator
    from evalapp.store.setup import init_db

    app = create_app({"INSTANCE": str(instance)})
    db = app.extensions["evalapp.db"]
    init_db(db)
    return [create_annotator(db, f"player{i}", is_admin=True)[1] for i in range(players)]


class Player(threading.Thread):
    def __init__(self, port: int, token: str, warmup: float, seconds: float):
        super().__init__(daemon=True)
        self.port, self.headers = port, {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
        self.warmup, self.seconds = warmup, seconds
        self.latencies: list[float] = []
        self.frames = 0
        self.steps = 0  # world steps made while measured (frames can skip steps when the page falls behind)
        self.error = ""

    def _conn(self) -> http.client.HTTPConnection:
        return http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)  # a start makes a world: seconds

    def _post(self, c: http.client.HTTPConnection, path: str, body: dict) -> dict:
        c.request("POST", path, json.dumps(body), self.headers)
        r = c.getresponse()
        data = json.loads(r.read() or b"{}")
        if r.status >= 400:
            raise RuntimeError(f"POST {path}: {r.status} {data.get('message')}")
        return data

    def run(self) -> None:
        try:
            self._run()
        except Exception as e:  # noqa: BLE001 - reported in the table
            self.error = f"{type(e).__name__}: {e}"

    def _run(self) -> None:
        c = self._conn()
        s = self._post(c, "/api/play/start", {"task": "collect_wood", "episode": 0})
        sid, tab = s["session"], s["tab"]
        sent: dict[int, float] = {}
        lock = threading.Lock()
        t0 = time.perf_counter()
        measure_from, stop_at = t0 + self.warmup, t0 + self.warmup + self.seconds

        def inputs() -> None:
            ci, seq = self._conn(), 0
            while time.perf_counter() < stop_at:
                seq += 1
                action = {"camera": [0.0, 3.0], **({"forward": 1} if (seq // 20) % 2 == 0 else {})}
                with lock:
                    sent[seq] = time.perf_counter()
                self._post(ci, f"/api/play/{sid}/input", {"tab": tab, "seq": seq, "action": action})
                time.sleep(0.05)

        feeder = threading.Thread(target=inputs, daemon=True)
        feeder.start()
        step, first = -1, None
        while (now := time.perf_counter()) < stop_at:
            c.request("GET", f"/api/play/{sid}/frame?tab={tab}&after={step}", headers=self.headers)
            r = c.getresponse()
            r.read()
            if r.status != 200:
                raise RuntimeError(f"frame: {r.status}")
            got = time.perf_counter()
            meta = json.loads(r.getheader("X-Play"))
            with lock:
                done = [q for q in sent if q <= meta["input_seq"]]
                for q in done:
                    if sent[q] >= measure_from:
                        self.latencies.append((got - sent[q]) * 1000)
                    del sent[q]
            if meta["step"] != step and now >= measure_from:
                self.frames += 1
                first = meta["step"] if first is None else first
                self.steps = meta["step"] - first
            step = meta["step"]
        feeder.join()
        self._post(c, f"/api/play/{sid}/discard", {"tab": tab})


def bench(players: int, args: argparse.Namespace) -> dict:
    with tempfile.TemporaryDirectory(prefix="evalapp-play-bench-") as tmp:
        tokens = prepare(Path(tmp), players)
        port = free_port()
        server = start_server([sys.executable, __file__, "--serve", tmp, str(port), args.size], port,
                              "/static/play.js", timeout=60)
        if server is None:
            raise SystemExit("the server did not start")
        try:
            ps = [Player(port, t, args.warmup, args.seconds) for t in tokens]
            for p in ps:
                p.start()
            for p in ps:
                p.join()
        finally:
            stop_server(server)
    lat = [x for p in ps for x in p.latencies]
    return {"players": players, "fps": [p.frames / args.seconds for p in ps],
            "sps": [p.steps / args.seconds for p in ps], "p50": pct(lat, 50),
            "p95": pct(lat, 95), "n": len(lat), "errors": [p.error for p in ps if p.error]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--players", default="1,4", help="comma-separated player counts, one run each")
    ap.add_argument("--seconds", type=float, default=10.0, help="measured seconds per run")
    ap.add_argument("--warmup", type=float, default=3.0, help="seconds before measuring (world made, JIT warm)")
    ap.add_argument("--size", default="640x360", help="frame size (the rollouts' default 640x360)")
    ap.add_argument("--serve", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve:
        serve(args.serve[0], int(args.serve[1]), args.serve[2])
        return 0
    rows = [bench(int(n), args) for n in args.players.split(",")]
    load = os.getloadavg()[0]
    print(f"\n/play on loopback, {args.size}, {args.seconds:.0f} s measured after {args.warmup:.0f} s warm-up, "
          f"{os.cpu_count()} CPUs, load average {load:.1f}")
    print(f"{'players':>7} {'fps min':>8} {'fps mean':>9} {'steps/s':>8} {'p50 ms':>7} {'p95 ms':>7} {'inputs':>7}  target")
    ok = True
    for r in rows:
        target = "20 fps, p95 < 100 ms" if r["players"] == 1 else "20 fps"
        met = min(r["fps"]) >= 19.0 and (r["players"] != 1 or r["p95"] < 100)
        ok &= met and not r["errors"]
        print(f"{r['players']:>7} {min(r['fps']):8.1f} {sum(r['fps']) / len(r['fps']):9.1f} "
              f"{sum(r['sps']) / len(r['sps']):8.1f} {r['p50']:7.1f} "
              f"{r['p95']:7.1f} {r['n']:>7}  {target}: {'met' if met else 'NOT met'}"
              + (f"  errors: {r['errors']}" if r["errors"] else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
