"""The embedded SkillForge world: a Minecraft-like voxel environment with MineRL's interface.

    from evalapp.sim import make_env
    env = make_env("collect_wood", seed=0)              # 640x360 pov; render_size=(128, 128): fast path
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step({"attack": 1})

See docs/sim.md for the engine API, task and expert interfaces, and the event names.
"""
# first, before the ray caster's first parallel loop: choosing numba's threading layer is _layer's import
from ._layer import THREADING_LAYER as THREADING_LAYER
from .actions import BUTTONS, KEYS, noop, validate  # noqa: F401
from .env import SimEnv, agent_view, make_env  # noqa: F401
