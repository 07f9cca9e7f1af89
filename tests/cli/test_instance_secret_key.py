"""The instance's secret key (evalapp.config.load_secret_key): made once, mode 600, and the same for every process
that opens a fresh instance folder at the same moment (`serve --processes N` starts its children together)."""
from __future__ import annotations

import multiprocessing
import stat
from pathlib import Path

from evalapp.config import load_secret_key


def _key(folder: str, start, out) -> None:
    start.wait()
    try:
        out.put(load_secret_key(Path(folder)))
    except Exception as e:  # noqa: BLE001 - the test reports it
        out.put(f"error: {e!r}")


def test_processes_opening_a_fresh_folder_at_once_share_one_key(tmp_path):
    for attempt in range(100):  # a fresh folder each time: the race is at the first open
        folder = tmp_path / f"inst{attempt}"
        # not fork: this process may have threads (a fork can deadlock); the server preloads the module (fast forks)
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload([__name__])
        start, out = ctx.Event(), ctx.Queue()
        procs = [ctx.Process(target=_key, args=(str(folder), start, out)) for _ in range(8)]
        for p in procs:
            p.start()
        start.set()
        keys = [out.get(timeout=30) for _ in procs]
        for p in procs:
            p.join()
        assert len(set(keys)) == 1 and len(keys[0]) == 64, keys
        path = folder / "secret_key"
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
        assert sorted(p.name for p in folder.iterdir()) == ["secret_key"]  # no temporary file left behind
        assert load_secret_key(folder) == keys[0]
