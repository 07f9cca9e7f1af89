"""The judging API under load: N concurrent simulated annotators against the app served by waitress.

Each simulated annotator (a thread with its own keep-alive HTTP connection and Bearer token) loops:
GET /api/next, fetch the first 64 KiB of both videos (Range, as a browser starts playback), wait
``--think`` seconds (watching; a real annotator takes 10-60 s), POST /api/judgments; every tenth
judgment is POSTed twice (the retry must return the same judgment). The server runs in its own
process (waitress, ``--threads`` worker threads) so that client threads do not steal its GIL.

Prints judgments/s, p50/p99 latency of /api/next and /api/judgments, and lost judgments (a 201
the database does not hold) and duplicated ones (two judgments for one assignment, or a retry that
answered a different judgment), which must both be 0. Target: p99 < 100 ms.

``--preload N`` first stores N judgments by other annotators (bulk insert), to check that
/api/next does not slow down as judgments accumulate (issue 6: report at 1k and 100k).

    .venv/bin/python benchmarks/app.py                      # 50 annotators, 60 s
    .venv/bin/python benchmarks/app.py --seconds 10 --preload 100000
    .venv/bin/python benchmarks/app.py --seconds 15 --compare-preload 1000,100000   # both, one after the other
    .venv/bin/python benchmarks/app.py --scheduler active --repeat-fraction 0.1 --compare-preload 1000,100000
    .venv/bin/python benchmarks/app.py --processes 4                        # 4 server processes on one port
    .venv/bin/python benchmarks/app.py --processes 4 --think 0              # capacity: compare with --processes 1

``--rate R`` sets the load instead of the think time: the annotators together start R judgment cycles a second
(each every ``annotators/R`` s on average), so one run says what latency a given throughput costs; a server that
cannot keep up makes fewer judgments than R.

``--clients K`` spreads the annotators over K client processes (threads in each): real annotators are separate
browsers, and 50 threads in one process wait for its one GIL, a wait every latency measured then includes.

``--compare-preload A,B`` runs the whole benchmark once per preload size (fresh instance each) and
ends with one table: /api/next p50/p99 at each size and the ratio to the first (issue 6: p99 must not
grow with stored judgments). ``--scheduler`` / ``--repeat-fraction`` / ``--gold-fraction`` set the
study's protocol (the queue of ``balanced``/``active``, repeats and gold pairs are then on the hot path).
"""
from __future__ import annotations

import argparse
import http.client
import json
import multiprocessing
import os
import random
import subprocess
import sys
import tempfile
import threading
import time
from datetime import timedelta
from pathlib import Path
from types import SimpleNamespace
from typing import Callable

import numpy as np
from _loopback import free_port, stop_server

AGENTS = ("GROOT", "VPT(bc)", "STEVE-1", "random", "scripted")
VIDEOS_PER_AGENT_TASK = 3


def make_clip(path: Path, seed: int, seconds: float = 2.0, fps: int = 10, size: int = 64) -> None:
    import av

    rng = np.random.default_rng(seed)
    bg = rng.integers(0, 255, 3, dtype=np.uint8)
    with av.open(str(path), "w", format="mp4", options={"movflags": "+faststart"}) as out:
        s = out.add_stream("libx264", rate=fps, options={"preset": "ultrafast"})
        s.width = s.height = size
        s.pix_fmt = "yuv420p"
        for i in range(int(seconds * fps)):
            img = np.empty((size, size, 3), np.uint8)
            img[:] = bg
            img[20:36, (i * 3) % 48:(i * 3) % 48 + 16] = 255 - bg
            for p in s.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                out.mux(p)
        for p in s.encode():
            out.mux(p)


def prepare(instance: Path, annotators: int, preload: int, scheduler: str = "uniform", repeat_fraction: float = 0.0,
            gold_fraction: float = 0.0) -> list[str]:
    """A fresh instance: 30 tasks x 5 agents x 3 videos, ``annotators`` tokens, ``preload`` judgments,
    the default study with the given scheduler and repeat/gold shares (gold: one pair per task)."""
    from sqlalchemy import insert, select

    from evalapp import config
    from evalapp.store.annotators import create_annotator
    from evalapp.store.catalog import get_or_create_agent
    from evalapp.store.db import Database
    from evalapp.store.studies import ensure_default_study
    from evalapp.store.models import Assignment, GoldPair, Judgment, Study, Task, Video, utcnow
    from evalapp.store.setup import init_db
    from evalapp.media.videos import store_video

    cfg = config.default_config(instance)
    video_dir = Path(cfg["VIDEO_DIR"])
    video_dir.mkdir(parents=True, exist_ok=True)
    db = Database(cfg["DATABASE_URL"])
    init_db(db)
    study = ensure_default_study(db)
    # a few real H.264 files, shared by many rows (unique per agent and task is all the schema asks)
    files = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(VIDEOS_PER_AGENT_TASK):
            src = Path(tmp) / f"clip{i}.mp4"
            make_clip(src, i)
            stored = store_video(src, video_dir)  # into the serving format: only such rows are served
            files.append(stored)
    with db.write() as s:
        tasks = list(s.scalars(select(Task.id)))
        for name in AGENTS:
            agent = get_or_create_agent(s, name)
            for t in tasks:
                for stored in files:
                    s.add(Video(**stored.columns(), source_sha256=stored.sha256, agent_id=agent.id, task_id=t,
                                origin="demo"))
    with db.write() as s:
        st = s.get(Study, study.id)
        st.scheduler, st.repeat_fraction, st.gold_fraction = scheduler, repeat_fraction, gold_fraction
        if gold_fraction:
            firsts: dict[str, list[int]] = {}
            for vid, tid in s.execute(select(Video.id, Video.task_id).order_by(Video.id)):
                firsts.setdefault(tid, []).append(vid)
            for _, vids in firsts.items():  # first video of the first two agents
                s.add(GoldPair(video_a_id=vids[0], video_b_id=vids[VIDEOS_PER_AGENT_TASK], expected="a"))
    tokens = [create_annotator(db, f"bench{i:02d}")[1] for i in range(annotators)]
    if preload:
        rng = random.Random(0)
        others = [create_annotator(db, f"preload{i:02d}")[0].id for i in range(20)]
        with db.session() as s:
            by_task: dict[str, list[tuple[int, int]]] = {}
            for vid, aid, tid in s.execute(select(Video.id, Video.agent_id, Video.task_id)):
                by_task.setdefault(tid, []).append((vid, aid))
        now = utcnow()
        done = 0
        while done < preload:
            n = min(20000, preload - done)
            assignments, judgments = [], []
            with db.write() as s:
                base = (s.scalar(select(Assignment.id).order_by(Assignment.id.desc()).limit(1)) or 0) + 1
                for k in range(n):
                    t = rng.choice(tasks)
                    (va, aa), (vb, ab) = rng.sample(by_task[t], 2)
                    while aa == ab:
                        (va, aa), (vb, ab) = rng.sample(by_task[t], 2)
                    aid = base + k
                    who = others[k % len(others)]
                    assignments.append(dict(id=aid, study_id=study.id, annotator_id=who, task_id=t, left_video_id=va,
                                            right_video_id=vb, left_token=f"p{aid}l", right_token=f"p{aid}r",
                                            created_at=now, expires_at=now + timedelta(hours=1)))
                    judgments.append(dict(assignment_id=aid, study_id=study.id, annotator_id=who,
                                          outcome=rng.choice(("left", "right")), created_at=now))
                s.execute(insert(Assignment), assignments)
                s.execute(insert(Judgment), judgments)
            done += n
    db.dispose()
    return tokens


def serve(instance: str, port: int, threads: int, reuse_port: bool = False) -> None:
    """The server process: the real app factory on the benchmark's instance, served by waitress (``reuse_port``:
    one of ``--processes`` on a shared port, as `evalapp serve --processes N` runs them)."""
    os.environ["EVALAPP_INSTANCE"] = instance
    import logging

    from waitress import serve as waitress_serve

    from evalapp import create_app
    from evalapp.cli.serving import tune_for_serving

    logging.getLogger("waitress.queue").setLevel(logging.ERROR)  # "task queue depth" warnings are the point here
    app = create_app()
    from evalapp.arena.serving import warm_up
    from evalapp.web.db import get_db

    t0 = time.perf_counter()
    with app.app_context():
        warmed = warm_up(get_db())  # what `evalapp serve` should do at start (see docs/web.md)
    tune_for_serving()  # as `evalapp serve` runs: the GIL switch interval, the start-up objects frozen
    print(f"server warmed {', '.join(warmed)} in {time.perf_counter() - t0:.2f} s", flush=True)
    if reuse_port:
        from evalapp.cli.processes import reuse_port_socket

        where = {"sockets": [reuse_port_socket("127.0.0.1", port)]}
    else:
        where = {"host": "127.0.0.1", "port": port}
    waitress_serve(app, threads=threads, connection_limit=1000, channel_timeout=120, ident="", **where)


def wait_for_servers(servers: list, port: int, timeout: float = 60.0) -> bool:
    """Whether every server process printed that it warmed up and the port answers, before ``timeout``."""
    deadline = time.time() + timeout
    while True:
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=2)
            c.request("GET", "/api/next")
            c.getresponse().read()
            if len(servers) == 1:
                return True
            # each child binds its own socket: give the rest time to finish warming (they listen after it)
            time.sleep(min(5.0, max(0.0, deadline - time.time())))
            return all(s.poll() is None for s in servers)
        except OSError:
            if time.time() > deadline or any(s.poll() is not None for s in servers):
                return False
            time.sleep(0.2)


class Annotator(threading.Thread):
    def __init__(self, port: int, token: str, start: float, measure_from: float, until: float, think: float,
                 seed: int, period: float = 0.0) -> None:
        super().__init__(daemon=True)
        self.port, self.start_at, self.measure_from, self.until, self.think = port, start, measure_from, until, think
        self.period = period  # > 0: one judgment cycle every ``period`` s on average (``--rate``), think is ignored
        self.headers = {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
        self.rng = random.Random(seed)
        self.next_ms: list[float] = []
        self.post_ms: list[float] = []
        self.in_window = 0  # judgments POSTed (201) between measure_from and until: the throughput
        self.confirmed: dict[int, int] = {}  # assignment -> judgment id (201s)
        self.errors: list[str] = []
        self.mismatched_retries = 0
        self.exhausted = False

    def request(self, method, path, body=None, headers=None):
        for attempt in range(2):
            try:
                self.conn.request(method, path, body=body, headers=headers or self.headers)
                r = self.conn.getresponse()
                return r.status, r.read()
            except (http.client.HTTPException, OSError):
                self.conn.close()
                self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
                if attempt:
                    raise

    def run(self) -> None:
        self.conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        n = 0
        time.sleep(max(0.0, self.start_at - time.perf_counter()))  # annotators arrive spread out
        try:
            while time.perf_counter() < self.until:
                t0 = time.perf_counter()
                measured = t0 >= self.measure_from
                status, data = self.request("GET", "/api/next")
                if measured:
                    self.next_ms.append((time.perf_counter() - t0) * 1000)
                if status != 200:
                    self.errors.append(f"next {status} {data[:100]!r}")
                    return
                pair = json.loads(data)
                if pair["assignment"] is None:
                    self.exhausted = True
                    return
                for side in ("left", "right"):
                    st, _ = self.request("GET", pair[side]["url"], headers=dict(self.headers, Range="bytes=0-65535"))
                    if st not in (200, 206):
                        self.errors.append(f"video {st}")
                if self.period:  # watch for whatever is left of this cycle's period
                    time.sleep(max(0.0, self.rng.uniform(0.5, 1.5) * self.period - (time.perf_counter() - t0)))
                elif self.think:
                    time.sleep(self.rng.uniform(0.5, 1.5) * self.think)
                body = json.dumps({"assignment": pair["assignment"], "outcome": self.rng.choice(("left", "right")),
                                   "watched_ms": {"left": 2000, "right": 2000}})
                t0 = time.perf_counter()
                status, data = self.request("POST", "/api/judgments", body=body)
                if measured:
                    self.post_ms.append((time.perf_counter() - t0) * 1000)
                if status != 201:
                    self.errors.append(f"post {status} {data[:100]!r}")
                    continue
                jid = json.loads(data)["judgment"]["id"]
                self.confirmed[pair["assignment"]] = jid
                self.in_window += self.measure_from <= t0 < self.until
                n += 1
                if n % 10 == 0:
                    status, data = self.request("POST", "/api/judgments", body=body)
                    if status != 200 or json.loads(data)["judgment"]["id"] != jid:
                        self.mismatched_retries += 1
        except Exception as e:  # noqa: BLE001 - reported below
            self.errors.append(repr(e))
        finally:
            self.conn.close()


def make_annotators(port: int, tokens: list[tuple[int, str]], start: float, warmup: float, seconds: float,
                    think: float, spread: float, n_all: int, period: float) -> list[Annotator]:
    """The annotators of (index, token) pairs; annotator i arrives at ``start + spread * i / n_all`` (perf_counter)."""
    return [Annotator(port, tok, start + spread * i / n_all, start + warmup, start + warmup + seconds, think, seed=i,
                      period=period) for i, tok in tokens]


def run_all(workers: list[Annotator]) -> None:
    for w in workers:
        w.start()
    for w in workers:
        w.join()


def annotators_in_process(port: int, tokens: list[tuple[int, str]], start_epoch: float, warmup: float, seconds: float,
                          think: float, spread: float, n_all: int, period: float, out) -> None:
    """One client process's share of the annotators (``--clients``): their threads, results put on ``out``.
    Times travel as wall-clock epochs (perf_counter is per process)."""
    start = start_epoch + (time.perf_counter() - time.time())
    workers = make_annotators(port, tokens, start, warmup, seconds, think, spread, n_all, period)
    run_all(workers)
    out.put([{"next_ms": w.next_ms, "post_ms": w.post_ms, "in_window": w.in_window, "confirmed": w.confirmed,
              "errors": w.errors, "mismatched_retries": w.mismatched_retries, "exhausted": w.exhausted}
             for w in workers])


class Probe(threading.Thread):
    """The server's floor under the same load: a static file fetched every 50 ms (no database, no auth).

    The ratio p99(/api/next) / p99(static) says how much the judging code adds on top of whatever the
    machine (shared, busy) makes every request cost.
    """

    def __init__(self, port: int, measure_from: float, until: float) -> None:
        super().__init__(daemon=True)
        self.port, self.measure_from, self.until = port, measure_from, until
        self.ms: list[float] = []

    def run(self) -> None:
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        while time.perf_counter() < self.until:
            t0 = time.perf_counter()
            conn.request("GET", "/static/app.css")
            conn.getresponse().read()
            if t0 >= self.measure_from:
                self.ms.append((time.perf_counter() - t0) * 1000)
            time.sleep(0.05)
        conn.close()


def cpu_times() -> list[int]:
    """The machine's CPU time counters (/proc/stat's first line; [] where there is none)."""
    try:
        with open("/proc/stat") as f:
            return [int(x) for x in f.readline().split()[1:]]
    except OSError:
        return []


def stolen_share(before: list[int], after: list[int]) -> float:
    """The share of CPU time the hypervisor took between two :func:`cpu_times` (field 8, steal)."""
    if len(before) < 8 or len(after) < 8:
        return float("nan")
    d = [b - a for a, b in zip(before, after)]
    return d[7] / max(1, sum(d[:8]))


def proc_stat(pid: int | str) -> list[str]:
    """/proc/PID/stat's fields after the command name (state, ppid, ...); [] for a process that has gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except OSError:
        return []


def process_cpu_s(pid: int) -> float:
    """CPU seconds (user + system) a live process has used so far; 0 for one that has gone."""
    fields = proc_stat(pid)
    if not fields:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime (stat fields 14, 15)


def database_pids() -> list[int]:
    """The throwaway PostgreSQL cluster's processes (the postmaster named by ``BENCH_POSTMASTER_PID`` and its
    children: one backend per pooled connection, the writer, the WAL writer ...); [] on SQLite, whose work is done
    inside the server processes."""
    root = os.environ.get("BENCH_POSTMASTER_PID")
    if not root:
        return []
    children = [int(e) for e in os.listdir("/proc") if e.isdigit() and proc_stat(e)[1:2] == [root]]
    return [int(root), *children]


class CpuByRole(threading.Thread):
    """CPU seconds used by the servers, the clients (this process included) and the database over the measured
    window (from ``measure_from`` to ``until``, perf_counter times): on a machine of few cores the ratio of N server
    processes to one is bounded by how the CPU splits (docs/deploy.md, "Where the CPU goes")."""

    def __init__(self, roles: dict[str, "list[int] | Callable[[], list[int]]"], measure_from: float,
                 until: float) -> None:
        super().__init__(daemon=True)
        self.roles, self.measure_from, self.until = roles, measure_from, until
        self.used: dict[str, float] = {}

    def snapshot(self) -> dict[str, dict[int, float]]:
        # the database's processes are listed again each time: a pool opens backends under load
        return {role: {pid: process_cpu_s(pid) for pid in (pids() if callable(pids) else pids)}
                for role, pids in self.roles.items()}

    def run(self) -> None:
        time.sleep(max(0.0, self.measure_from - time.perf_counter()))
        before = self.snapshot()
        time.sleep(max(0.0, self.until - time.perf_counter()))
        after = self.snapshot()
        # a process first seen at the end started inside the window: all its CPU time is the window's
        self.used = {role: sum(t - before[role].get(pid, 0.0) for pid, t in after[role].items() if t)
                     for role in self.roles}


def check_database(instance: Path, confirmed: dict[int, int]) -> tuple[int, int, int]:
    """(lost, duplicated, stored) for the benchmark annotators' judgments."""
    from sqlalchemy import func, select

    from evalapp import config
    from evalapp.store.db import Database
    from evalapp.store.models import Annotator, Judgment

    db = Database(config.default_config(instance)["DATABASE_URL"])
    with db.session() as s:
        rows = s.execute(select(Judgment.assignment_id, Judgment.id).join(Annotator, Annotator.id == Judgment.annotator_id)
                         .where(Annotator.name.like("bench%"))).all()
        dup = s.scalar(select(func.count()).select_from(
            select(Judgment.assignment_id).group_by(Judgment.assignment_id).having(func.count() > 1).subquery()))
    db.dispose()
    stored = dict(rows)
    lost = sum(1 for a, j in confirmed.items() if stored.get(a) != j)
    return lost, int(dup or 0), len(stored)


def pct(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q)) if xs else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--annotators", type=int, default=50)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--think", type=float, default=1.0,
                    help="mean seconds between getting a pair and judging it (0 = flat out; default 1)")
    ap.add_argument("--rate", type=float, default=None,
                    help="judgments/s the annotators together offer (each starts a cycle every annotators/rate s on "
                         "average, jittered x0.5-1.5; replaces --think): the load is set, the latency measured")
    ap.add_argument("--threads", type=int, default=8, help="waitress worker threads (per process)")
    ap.add_argument("--processes", type=int, default=1,
                    help="server processes on one port (SO_REUSEPORT, as `evalapp serve --processes N`)")
    ap.add_argument("--clients", type=int, default=1,
                    help="client processes the annotators are spread over (1: all threads of this process, whose "
                         "one GIL then adds its own waits to every latency measured)")
    ap.add_argument("--database", choices=("sqlite", "postgresql"), default="sqlite",
                    help="the store (postgresql: a throwaway cluster started as the tests start it, fsync off)")
    ap.add_argument("--warmup", type=float, default=3.0,
                    help="seconds at the start (annotators arriving, caches filling) left out of the latencies")
    ap.add_argument("--preload", type=int, default=0, help="judgments stored beforehand by other annotators")
    ap.add_argument("--compare-preload", default=None, metavar="N,M,...",
                    help="run once per preload size (fresh instance each) and compare /api/next latency")
    ap.add_argument("--scheduler", default="uniform", help="the study's scheduler: uniform, balanced or active")
    ap.add_argument("--repeat-fraction", type=float, default=0.0, help="share of pairs re-served for agreement")
    ap.add_argument("--gold-fraction", type=float, default=0.0, help="share of pairs drawn from gold pairs")
    ap.add_argument("--instance", type=Path, default=None, help="instance folder (default: a temporary one)")
    ap.add_argument("--serve", nargs=4, metavar=("INSTANCE", "PORT", "THREADS", "REUSE"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.serve:
        serve(args.serve[0], int(args.serve[1]), int(args.serve[2]), args.serve[3] == "1")
        return 0
    if args.processes < 1:
        ap.error(f"--processes must be at least 1, got {args.processes}")
    if args.rate is not None and args.rate <= 0:
        ap.error(f"--rate must be above 0 judgments/s, got {args.rate}")
    if not 1 <= args.clients <= args.annotators:
        ap.error(f"--clients must be between 1 and --annotators ({args.annotators}), got {args.clients}")
    if args.database == "postgresql":
        return on_postgresql(args)
    if not args.compare_preload:
        return 0 if run(args, args.preload)["ok"] else 1
    try:
        sizes = [int(x) for x in args.compare_preload.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--compare-preload takes whole numbers separated by commas, got {args.compare_preload!r}")
    if args.instance is not None:
        ap.error("--compare-preload makes a fresh temporary instance per size: leave out --instance")
    results = []
    for n in sizes:
        print(f"=== preload {n} ===", flush=True)
        results.append(run(args, n))
    print(f"=== /api/next against stored judgments (scheduler {args.scheduler}) ===")
    print(f"{'preloaded':>10} {'p50 ms':>8} {'p99 ms':>8} {'p99/first':>10} {'static p99':>11} {'p99/static':>11} "
          f"{'load':>5}")
    first = results[0].get("next_p99") if results else None
    for r in results:
        if not r.get("ok") and "next_p99" not in r:
            print(f"{'?':>10} failed")
            continue
        print(f"{r['preload']:>10} {r['next_p50']:8.1f} {r['next_p99']:8.1f} {r['next_p99'] / first:10.2f} "
              f"{r['static_p99']:11.1f} {r['next_p99'] / r['static_p99']:11.2f} {r['load']:5.1f}")
    print("(p99/static: /api/next's p99 over a static file's p99 measured at the same time, the figure that"
          " survives a loaded machine)")
    return 0 if all(r.get("ok") for r in results) else 1


def on_postgresql(args) -> int:
    """One run against a throwaway PostgreSQL cluster (tests/helpers/postgres.py: Debian's server, a Unix socket,
    fsync and synchronous commit off, so the figures are the app's, not a disk's); the servers find it through
    EVALAPP_DATABASE_URL, as a deployment does (docs/deploy.md)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.helpers.postgres import NoPostgres, start

    try:
        cluster = start()
    except NoPostgres as e:
        print(f"PostgreSQL cannot be started here: {e}", file=sys.stderr)
        return 1
    try:
        os.environ["EVALAPP_DATABASE_URL"] = cluster.new_database("bench")
        os.environ["BENCH_POSTMASTER_PID"] = (cluster.root / "data" / "postmaster.pid").read_text().split()[0]
        print(f"database: {os.environ['EVALAPP_DATABASE_URL']} (throwaway cluster, fsync off)")
        return 0 if run(args, args.preload)["ok"] else 1
    finally:
        os.environ.pop("EVALAPP_DATABASE_URL", None)
        os.environ.pop("BENCH_POSTMASTER_PID", None)
        cluster.stop()


def run(args, preload: int) -> dict:
    """One benchmark run against a fresh (or the given) instance with ``preload`` judgments stored first."""
    tmp = None
    if args.instance is None:
        tmp = tempfile.TemporaryDirectory(prefix="evalapp-bench-")
        instance = Path(tmp.name)
    else:
        instance = args.instance.resolve()
        instance.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tokens = prepare(instance, args.annotators, preload, args.scheduler, args.repeat_fraction,
                     args.gold_fraction)
    print(f"prepared {instance} in {time.perf_counter() - t0:.1f} s: 30 tasks x {len(AGENTS)} agents x "
          f"{VIDEOS_PER_AGENT_TASK} videos, {args.annotators} annotators, {preload} preloaded judgments, scheduler {args.scheduler}")

    port = free_port()
    reuse = "1" if args.processes > 1 else "0"
    servers = [subprocess.Popen([sys.executable, __file__, "--serve", str(instance), str(port), str(args.threads),
                                 reuse]) for _ in range(args.processes)]
    try:
        if not wait_for_servers(servers, port):
            print("the server did not start", file=sys.stderr)
            return {"ok": False}
        # several client processes need a moment to start: the run begins 2 s later for them
        start = time.perf_counter() + (2.0 if args.clients > 1 else 0.0)
        until = start + args.warmup + args.seconds
        period = args.annotators / args.rate if args.rate else 0.0
        spread = min(args.warmup, max(period or args.think, 0.5))
        indexed = list(enumerate(tokens))
        probe = Probe(port, start + args.warmup, until)
        cpu_before = cpu_times()
        roles = {"server": [s.pid for s in servers], "clients": [os.getpid()], "database": database_pids}
        if args.clients == 1:
            workers = make_annotators(port, indexed, start, args.warmup, args.seconds, args.think, spread,
                                      len(tokens), period)
            cpu = CpuByRole(roles, start + args.warmup, until)
            cpu.start()
            probe.start()
            run_all(workers)
        else:
            ctx = multiprocessing.get_context("spawn")
            out = ctx.Queue()
            start_epoch = time.time() + (start - time.perf_counter())
            clients = [ctx.Process(target=annotators_in_process,
                                   args=(port, indexed[k::args.clients], start_epoch, args.warmup, args.seconds,
                                         args.think, spread, len(tokens), period, out))
                       for k in range(args.clients)]
            for c in clients:
                c.start()
            roles["clients"] += [c.pid for c in clients]
            cpu = CpuByRole(roles, start + args.warmup, until)
            cpu.start()
            probe.start()
            workers = [SimpleNamespace(**r) for _ in clients for r in out.get()]
            for c in clients:
                c.join()
        probe.join()
        cpu.join()
        stolen = stolen_share(cpu_before, cpu_times())
    finally:
        for server in servers:
            stop_server(server)

    confirmed = {a: j for w in workers for a, j in w.confirmed.items()}
    elapsed = args.seconds
    measured_judgments = sum(w.in_window for w in workers)
    lost, dup, stored = check_database(instance, confirmed)
    dup += sum(w.mismatched_retries for w in workers)
    nexts = [x for w in workers for x in w.next_ms]
    posts = [x for w in workers for x in w.post_ms]
    errors = [e for w in workers for e in w.errors]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{args.annotators} annotators, {elapsed:.1f} s measured after {args.warmup:g} s warm-up, "
          + (f"offered {args.rate:g} judgments/s, " if args.rate else f"think {args.think:g} s, ")
          + f"{args.processes} x waitress threads {args.threads}, {args.clients} client process(es), {os.cpu_count()} CPUs, "
          f"load average {load:.1f}, CPU stolen by the hypervisor {100 * stolen:.1f} %")
    print(f"judgments/s        {measured_judgments / elapsed:8.1f}   ({len(confirmed)} judgments in all, {stored} stored)")
    print(f"/api/next      p50 {pct(nexts, 50):6.1f} ms   p99 {pct(nexts, 99):6.1f} ms   ({len(nexts)} requests)")
    print(f"/api/judgments p50 {pct(posts, 50):6.1f} ms   p99 {pct(posts, 99):6.1f} ms   ({len(posts)} requests)")
    print(f"static file (floor) p50 {pct(probe.ms, 50):6.1f} ms   p99 {pct(probe.ms, 99):6.1f} ms   "
          f"(ratio p99 next/static {pct(nexts, 99) / pct(probe.ms, 99):.1f})")
    if measured_judgments and cpu.used:
        split = ", ".join(f"{role} {1000 * sec / measured_judgments:.1f}" for role, sec in cpu.used.items()
                          if role != "database" or args.database == "postgresql")
        print(f"CPU per judgment   {split} ms ({sum(cpu.used.values()) / elapsed:.2f} of {os.cpu_count()} CPUs busy)")
    print(f"lost judgments     {lost}")
    print(f"duplicated         {dup}")
    if errors:
        print(f"errors             {len(errors)} (first: {errors[0]})")
    if any(w.exhausted for w in workers):
        print("note: some annotators ran out of pairs")
    ok = lost == 0 and dup == 0 and not errors
    p99 = max(pct(nexts, 99), pct(posts, 99))
    print(f"target p99 < 100 ms: {'met' if p99 < 100 else 'NOT met'} (worst p99 {p99:.1f} ms)")
    if tmp is not None:
        tmp.cleanup()
    return {"ok": ok, "preload": preload, "next_p50": pct(nexts, 50), "next_p99": pct(nexts, 99),
            "post_p99": pct(posts, 99), "stolen": stolen, "static_p99": pct(probe.ms, 99), "load": load,
            "judgments_per_s": measured_judgments / elapsed}



if __name__ == "__main__":
    sys.exit(main())
