"""The ray caster's threading layer: oneTBB by default where the wheel is installed, the environment's choice when
it names one, and the same frame whichever layer draws it. Each case runs in a fresh interpreter because numba
fixes its layer at the first parallel call of a process."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

_PROBE = """
import json, sys, numpy as np
from evalapp.sim import make_env
import numba
env = make_env("collect_wood", seed=3, render_size=(128, 128))
obs, _ = env.reset()
for _ in range(5):
    obs, *_ = env.step({"forward": 1, "camera": [2.0, 9.0]})
np.save(sys.argv[1], obs["pov"])
print(json.dumps({"layer": numba.threading_layer()}))
"""


def _probe(tmp_path, name, layer=None):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    if layer:
        env["NUMBA_THREADING_LAYER"] = layer
    out = tmp_path / f"{name}.npy"
    r = subprocess.run([sys.executable, "-c", _PROBE, str(out)], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])["layer"], np.load(out)


@pytest.mark.skipif(platform.machine() != "x86_64" or not sys.platform.startswith("linux"),
                    reason="the tbb wheel is a dependency on x86-64 Linux only")
def test_tbb_by_default_workqueue_when_asked_and_the_same_frame(tmp_path):
    layer, frame = _probe(tmp_path, "default")
    assert layer == "tbb"
    layer2, frame2 = _probe(tmp_path, "workqueue", "workqueue")
    assert layer2 == "workqueue"
    assert np.array_equal(frame, frame2)


def test_without_a_usable_onetbb_the_choice_falls_back_to_workqueue(monkeypatch):
    import numba

    from evalapp.sim import threads

    monkeypatch.setattr(threads, "_tbb_library", lambda: None)
    monkeypatch.setattr(threads, "_LIB", "libtbb-not-installed.so.12")
    assert threads.tbb_available() is False
    monkeypatch.setattr(numba.config, "THREADING_LAYER", numba.config.THREADING_LAYER)  # restored afterwards
    monkeypatch.delenv("NUMBA_THREADING_LAYER", raising=False)
    assert threads.choose_threading_layer() == "workqueue"
    assert numba.config.THREADING_LAYER == "workqueue"
    monkeypatch.setenv("NUMBA_THREADING_LAYER", "omp")
    assert threads.choose_threading_layer() == "omp"            # the environment's choice is left to numba
