"""The wheel works like the clone: built from this checkout, installed non-editable into a fresh virtual environment,
its `evalapp` serves `/`, a templated page and a static file with 200 (templates/ and static/ ride inside the wheel).

Slow (building and installing a 40 MB wheel): ``.venv/bin/pytest -m slow tests/test_wheel.py -p no:xdist``.
Nothing is downloaded: the wheel is built without build isolation (hatchling comes with the test extra) and
installed with ``--no-index --no-deps``; the fresh environment reaches the dependencies through a ``.pth`` file
naming this environment's site-packages, which comes after its own, so `evalapp` is imported from the wheel."""
import http.client
import os
import subprocess
import sys
import sysconfig
import time
import zipfile
from pathlib import Path

import pytest

from tests.helpers.server import free_port

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _get(port: int, path: str) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    conn.request("GET", path)
    r = conn.getresponse()
    return r.status, r.read()


def test_the_installed_wheel_serves_pages_and_static_files(tmp_path):
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
                    "-q", "-w", str(dist), str(ROOT)], check=True, cwd=tmp_path)
    wheel = next(dist.glob("skillforge_arena-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for rel in ("evalapp/templates/error.html", "evalapp/templates/home.html", "evalapp/templates/admin/home.html",
                "evalapp/static/app.css", "evalapp/static/judge.js"):
        assert rel in names, rel

    env_dir = tmp_path / "fresh"
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True)
    py = env_dir / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-index", "--no-deps", str(wheel)], check=True)
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          check=True, capture_output=True, text=True).stdout.strip()
    (Path(site) / "zz_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "EVALAPP_DATABASE_URL")}
    env.update(EVALAPP_INSTANCE=str(tmp_path / "instance"), OMP_NUM_THREADS="1")
    where = subprocess.run([str(py), "-c", "import evalapp; print(evalapp.__file__)"], check=True, cwd=tmp_path,
                           env=env, capture_output=True, text=True).stdout.strip()
    assert Path(where).is_relative_to(env_dir), where  # the wheel's copy, not this checkout
    evalapp_cmd = str(env_dir / "bin" / "evalapp")
    subprocess.run([evalapp_cmd, "init"], check=True, cwd=tmp_path, env=env, capture_output=True)

    port = free_port()
    with open(tmp_path / "serve.log", "wb") as log:
        proc = subprocess.Popen([evalapp_cmd, "serve", "--port", str(port), "--threads", "2"], cwd=tmp_path, env=env,
                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                status, body = _get(port, "/static/app.css")
                break
            except OSError:
                assert proc.poll() is None and time.monotonic() < deadline, (tmp_path / "serve.log").read_text()
                time.sleep(0.2)
        assert status == 200 and b"{" in body
        status, body = _get(port, "/")
        assert status == 200, body[:500]
        assert b"<html" in body.lower() and b"SkillForge" in body
        status, body = _get(port, "/no-such-page")  # answered by error.html, the template the report named
        assert status == 404 and b"<html" in body.lower(), body[:500]
        status, body = _get(port, "/static/judge.js")
        assert status == 200 and len(body) > 1000
    finally:
        proc.terminate()
        proc.wait(timeout=20)
