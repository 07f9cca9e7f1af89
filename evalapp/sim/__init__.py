"""The embedded SkillForge world: a Minecraft-like voxel environment with MineRL's interface.

    from evalapp.sim import make_env
    env = make_env("collect_wood", seed=0)              # 640x360 pov; render_size=(128, 128): fast path
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step({"attack": 1})

See docs/sim.md for the engine API, task and expert interfaces, and the event names.
"""
import os as _os

# numba's OpenMP layer spins at a barrier after every parallel loop: on a shared 2-core machine that cost
# ~15 ms a frame. The workqueue layer has no spin (measured 0.4 ms for a tiny frame vs 15 ms).
if "NUMBA_THREADING_LAYER" not in _os.environ:
    import numba as _numba
    _numba.config.THREADING_LAYER = "workqueue"

from .actions import BUTTONS, KEYS, noop, validate  # noqa: F401
from .env import SimEnv, agent_view, make_env  # noqa: F401
