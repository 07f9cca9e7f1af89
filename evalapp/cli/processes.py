"""``evalapp serve --processes N``: N waitress processes on one port, kept running by this one.

Each child is a plain ``evalapp serve`` that binds its own listening socket with ``SO_REUSEPORT`` (Linux), and the
kernel spreads new connections over them; a keep-alive connection stays with the child that accepted it. Nothing
about judging depends on which child answers (evalapp.arena.serving: the state that decides a pair is shared
through the database). The parent holds the port bound (not listening) so that a second ``serve`` on it fails at
once, restarts a child that dies, and ends them all on SIGTERM / SIGINT.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

RESTART_WINDOW_S = 10.0  # a child that dies within this of its start counts towards giving up
MAX_QUICK_DEATHS = 3


def reuse_port_socket(host: str, port: int, listen: bool = True) -> socket.socket:
    """A TCP socket bound to (host, port) with SO_REUSEPORT, listening unless ``listen`` is False."""
    if not hasattr(socket, "SO_REUSEPORT"):
        raise OSError("--processes needs SO_REUSEPORT (Linux); serve one process behind a proxy instead")
    family, kind, proto, _, addr = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    sock.bind(addr)
    if listen:
        sock.listen(1024)
    return sock


def _child(instance: Path, host: str, port: int, threads: int, play_port: int, plays: bool) -> subprocess.Popen:
    """A child ``evalapp serve``. The one that ``plays`` (the first) holds every /play episode of the instance and
    also listens on 127.0.0.1:``play_port``; the others forward /api/play/ there (evalapp.web.play): an episode lives
    in one process's memory, and SO_REUSEPORT sends each new connection to any child."""
    cmd = [sys.executable, "-m", "evalapp.cli", "--instance", str(instance), "serve", "--host", host, "--port",
           str(port), "--threads", str(threads), "--reuse-port"]
    env = {**os.environ, "EVALAPP_INSTANCE": str(instance), "EVALAPP_PLAY_PORT": str(play_port),
           "EVALAPP_PLAY_OWNER": "1" if plays else ""}
    return subprocess.Popen(cmd, env=env)


def serve_processes(instance: Path, host: str, port: int, threads: int, processes: int,
                    echo: Callable[[str], None]) -> int:
    """Run ``processes`` children until a signal ends them; returns the exit status (1: children kept dying)."""
    try:
        hold = reuse_port_socket(host, port, listen=False)
    except OSError as e:
        raise OSError(f"cannot bind {host}:{port}: {e.strerror or e}") from None
    stopping = []

    def stop(signum: int, _frame: object) -> None:
        stopping.append(signum)

    play_hold = reuse_port_socket("127.0.0.1", 0, listen=False)  # the playing child's own port, kept for it
    play_port = play_hold.getsockname()[1]
    old = {s: signal.signal(s, stop) for s in (signal.SIGTERM, signal.SIGINT)}
    children = [(_child(instance, host, port, threads, play_port, k == 0), time.monotonic()) for k in range(processes)]
    echo(f"serving with {processes} processes (pids {', '.join(str(p.pid) for p, _ in children)}), "
         f"{threads} threads each")
    quick_deaths, status = 0, 0
    try:
        while not stopping:
            time.sleep(0.5)
            for k, (proc, started) in enumerate(children):
                if proc.poll() is None or stopping:
                    continue
                quick_deaths += time.monotonic() - started < RESTART_WINDOW_S
                if quick_deaths >= MAX_QUICK_DEATHS:
                    echo(f"process {proc.pid} exited with {proc.returncode}; children keep dying at start, stopping")
                    status = 1
                    stopping.append(0)
                    break
                echo(f"process {proc.pid} exited with {proc.returncode}; starting another")
                children[k] = (_child(instance, host, port, threads, play_port, k == 0), time.monotonic())
    finally:
        for proc, _ in children:
            if proc.poll() is None:
                proc.terminate()
        for proc, _ in children:
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=15)
        hold.close()
        play_hold.close()
        for s, handler in old.items():
            signal.signal(s, handler)
    return status
