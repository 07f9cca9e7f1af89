"""Which numba threading layer runs the ray caster's parallel loop, chosen before its first call.

The ray caster launches one parallel loop a frame. At 128x128 that loop is ~2 ms, so the layer's cost to
start and join its threads is a sizeable share of a step:

* ``tbb`` (Intel oneTBB, the ``tbb`` wheel on PyPI): workers wait briefly, then sleep. The fast path ran
  at 494 steps/s against 351-357 with workqueue on this 2-core VM, and 640x360 at 120-125 against 114
  (``benchmarks/sim.py``, alternated runs). numba also documents it as safe under threads and fork.
* ``workqueue`` (numba's own): always available, but its workers are woken through a queue per loop, and
  it aborts when two Python threads enter a parallel function at once.
* ``omp``: its workers spin at the barrier after each loop, which starves anything else on a shared
  machine (the 640x360 path fell to 90 steps/s); used only when asked for.

``NUMBA_THREADING_LAYER`` set in the environment always wins (oneTBB is still loaded for the layers that may use it). The ``tbb`` wheel puts ``libtbb.so.12`` in
the environment's ``lib/`` folder, which the loader does not search, so it is loaded here by its path
before numba's TBB pool (linked against that name) is imported.
"""
from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

_LIB = "libtbb.so.12"
_MIN_INTERFACE = 12060          # oneTBB 2021.6, the oldest numba's TBB layer runs on (numba's own check)


def _tbb_library() -> Path | None:
    """The path of the ``tbb`` wheel's shared library, or None where the wheel is not installed."""
    try:
        from importlib import metadata
        dist = metadata.distribution("tbb")
    except Exception:  # noqa: BLE001 - not installed (or no metadata): fall back
        return None
    for f in dist.files or ():
        if f.name == _LIB:
            p = Path(dist.locate_file(f)).resolve()
            if p.exists():
                return p
    p = Path(sys.prefix) / "lib" / _LIB
    return p if p.exists() else None


def tbb_available() -> bool:
    """Load oneTBB and numba's TBB pool; True when numba can run parallel loops on TBB (an older oneTBB
    than numba accepts counts as absent: numba would refuse it at the first parallel call instead)."""
    if sys.platform.startswith("linux"):
        lib = _tbb_library()
        try:
            handle = ctypes.CDLL(str(lib) if lib is not None else _LIB, mode=ctypes.RTLD_GLOBAL)
            version = handle.TBB_runtime_interface_version
            version.restype = ctypes.c_int
            if version() < _MIN_INTERFACE:
                return False
        except (OSError, AttributeError):
            return False
    try:
        import numba.np.ufunc.tbbpool  # noqa: F401  (raises ImportError without a loadable libtbb)
    except ImportError:
        return False
    return True


def choose_threading_layer() -> str:
    """Set numba's threading layer for this process (unless the environment names one) and return it."""
    import numba
    asked = os.environ.get("NUMBA_THREADING_LAYER", "").strip().lower()
    if asked:
        if asked in ("tbb", "default", "safe", "threadsafe", "forksafe"):
            tbb_available()            # load the wheel's libtbb so that numba can find it
        return asked
    layer = "tbb" if tbb_available() else "workqueue"
    numba.config.THREADING_LAYER = layer
    return layer
