"""/play under `evalapp serve --processes 2`: every new connection finds the episode (a request that reaches the
other process is forwarded to the one that plays it), and headless Chromium plays an episode to a stored video."""
from __future__ import annotations

import http.client
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.helpers.browser import chromium, signed_in_page
from tests.helpers.server import CHECKOUT, free_port

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def fresh(port: int, method: str, path: str, token: str, body: dict | None = None):
    """One request on a new connection (SO_REUSEPORT may hand it to either process)."""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    c.request(method, path, None if body is None else json.dumps(body),
              {"Authorization": f"Bearer {token}", "Content-Type": "application/json"})
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data, r


def test_play_works_on_every_process_of_serve_processes_2(make_instance, tmp_path):
    from evalapp.store.annotators import create_annotator

    inst = make_instance()
    _, token = create_annotator(inst.db, "boss", is_admin=True)
    port = free_port()
    env = {**os.environ, "EVALAPP_INSTANCE": str(inst.folder), "PYTHONPATH": str(CHECKOUT), "OMP_NUM_THREADS": "1"}
    log_path = tmp_path / "serve.log"
    log = open(log_path, "wb")
    parent = subprocess.Popen([sys.executable, "-m", "evalapp.cli", "serve", "--port", str(port), "--processes", "2",
                               "--threads", "4"], env=env, stdout=log, stderr=subprocess.STDOUT,
                              start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and log_path.read_text().count("serving on") < 2:
            time.sleep(0.2)
        assert log_path.read_text().count("serving on") == 2, log_path.read_text()
        status, data, _ = fresh(port, "POST", "/api/play/start", token, {"task": "collect_wood"})
        assert status == 201, data
        s = json.loads(data)
        answers = [fresh(port, "GET", f"/api/play/{s['session']}", token)[0] for _ in range(12)]
        assert answers == [200] * 12  # before: 5 of 12 met the other process and got 410
        for after in (-1, 0, 1):
            status, jpeg, r = fresh(port, "GET", f"/api/play/{s['session']}/frame?tab={s['tab']}&after={after}", token)
            assert status == 200 and jpeg[:2] == b"\xff\xd8" and json.loads(r.getheader("X-Play"))["session"]
        assert fresh(port, "POST", "/api/play/start", token, {"task": "collect_wood"})[0] == 409  # one per player
        assert fresh(port, "POST", f"/api/play/{s['session']}/discard", token, {"tab": s["tab"]})[0] == 200

        with chromium() as browser:  # the page, on keep-alive connections to whichever process took them
            page = signed_in_page(browser, f"http://127.0.0.1:{port}", token, viewport={"width": 1280, "height": 720})
            page.goto(f"http://127.0.0.1:{port}/play?task=collect_wood")
            page.click("#start")
            page.wait_for_function("() => window.playStats.frames > 10", timeout=60000)
            page.keyboard.down("w")
            time.sleep(1.0)
            page.keyboard.up("w")
            page.click("#finish")
            page.wait_for_function("() => /^Saved/.test(document.getElementById('status').textContent)",
                                   timeout=90000)
        listed = subprocess.run([sys.executable, "-m", "evalapp.cli", "videos", "list", "--agent", "HUMAN",
                                 "--format", "json"], env=env, capture_output=True, text=True, check=True)
        assert [v["agent"] for v in json.loads(listed.stdout)] == ["HUMAN"]
    finally:
        parent.send_signal(signal.SIGTERM)
        parent.wait(timeout=60)
        log.close()
    assert parent.returncode == 0
