"""What the HTTP benchmarks share: the app's server process on a free 127.0.0.1 port, waited for until it answers.
A module, not a benchmark (`make bench` skips ``_*.py``); the scripts import it from their own folder."""
from __future__ import annotations

import http.client
import socket
import subprocess
import time


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(argv: list[str], port: int, probe: str, timeout: float) -> subprocess.Popen | None:
    """Start ``argv`` (a server that listens on 127.0.0.1:``port``) and wait until ``GET probe`` answers: the
    process, or None (and the process stopped) if it exits or does not answer within ``timeout`` seconds."""
    server = subprocess.Popen(argv)
    deadline = time.time() + timeout
    while True:
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=2)
            c.request("GET", probe)
            c.getresponse().read()
            return server
        except OSError:
            if time.time() > deadline or server.poll() is not None:
                stop_server(server)
                return None
            time.sleep(0.2)


def stop_server(server: subprocess.Popen) -> None:
    server.terminate()
    server.wait(timeout=10)
