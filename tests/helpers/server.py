"""`evalapp serve` as a real subprocess on an instance folder, running this checkout's code (not the installed one)."""
from __future__ import annotations

import http.client
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import evalapp

CHECKOUT = Path(evalapp.__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(folder: Path, port: int, log: Path, threads: int = 8, timeout: float = 90.0,
                 database_url: str | None = None) -> subprocess.Popen:
    """Start `evalapp serve` on 127.0.0.1:``port`` for the instance ``folder`` (on ``database_url`` when given, else
    the instance's own SQLite file) and wait until it answers; its output goes to ``log`` (appended). Raises
    RuntimeError with the log's tail if it never answers."""
    env = {**os.environ, "EVALAPP_INSTANCE": str(folder), "PYTHONPATH": str(CHECKOUT), "OMP_NUM_THREADS": "1"}
    env.pop("EVALAPP_DATABASE_URL", None)
    if database_url is not None:
        env["EVALAPP_DATABASE_URL"] = database_url
    with open(log, "ab") as out:
        proc = subprocess.Popen([sys.executable, "-m", "evalapp.cli", "serve", "--port", str(port),
                                 "--threads", str(threads)], env=env, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        try:
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
            conn.request("GET", "/static/app.css")
            if conn.getresponse().status == 200:
                conn.close()
                return proc
        except OSError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError(f"evalapp serve did not answer on port {port}: {log.read_text()[-2000:]}")


def stop_server(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)
