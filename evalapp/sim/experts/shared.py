"""The scripted expert of a task from the shared start (evalapp/sim/tasks/shared.py): first select the task's
tool on the hotbar (the empty hand for tasks that start with none), as a player would, then the task's own
expert. After a slip (``slipped``: something else changed the selected slot) it presses back the slot it held."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..actions import noop
from .base import EXPERTS, Expert

if TYPE_CHECKING:
    from ..env import SimEnv
    from ..tasks.shared import SharedStartTask


class SharedStartExpert(Expert):
    def __init__(self, task_id: str, tool: str | None):
        self.inner = EXPERTS[task_id]()
        self.tool = tool

    def reset(self, env: SimEnv) -> None:
        super().reset(env)
        self.inner.reset(env)
        self.ready = False
        self.restore: int | None = None

    def slipped(self, held: int) -> None:
        """The selected slot was changed from ``held`` behind the expert's back: select it again first. Before the
        tool is chosen there is nothing to restore: the first key press picks the task's tool from any slot."""
        if self.ready:
            self.restore = held

    def _slot(self, env: SimEnv) -> int | None:
        """Hotbar slot (0-8) holding the tool, or an empty one for the bare hand; None if there is none."""
        slots = env.player.inventory.slots[:9]
        for i, s in enumerate(slots):
            if (s is None) if self.tool is None else (s is not None and s.item == self.tool):
                return i
        return None

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        if self.restore is not None:
            slot, self.restore = self.restore, None
            if env.player.inventory.selected != slot:
                return _press(slot)
        if not self.ready:
            slot = self._slot(env)
            if slot is not None and env.player.inventory.selected != slot:
                return _press(slot)
            self.ready = True
        return self.inner(obs, env)


def _press(slot: int) -> dict:
    a = noop()
    a[f"hotbar.{slot + 1}"] = 1
    return a


def make_shared_start_expert(task_id: str) -> SharedStartExpert:
    from ..tasks.shared import shared_start_task

    return SharedStartExpert(task_id, shared_start_task(task_id).tool)


def make_start_expert(task: SharedStartTask) -> SharedStartExpert:
    """The expert of a task played from a shared or group start (``task`` as the env holds it)."""
    return SharedStartExpert(task.id, task.tool)
