"""The ``python`` agent kind: a researcher's agent (``evalapp.agents.protocol``) loaded from ``package.module:factory``.

The entry is imported with the agent's ``path`` first on ``sys.path`` (the folder ``evalapp agents add`` ran in,
as uvicorn and gunicorn import an app from the current folder), the factory called once per process and
settings, and its object given each episode. Every call into the researcher's code is guarded: what it raises or
returns wrongly becomes an :class:`AgentFailed` naming the agent and the step, which fails the episode alone.
"""
from __future__ import annotations

import importlib
from collections import OrderedDict
import json
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

from ..sim.actions import validate
from .failures import AgentFailed

if TYPE_CHECKING:
    from .registry import AgentError, AgentSpec
    from .references import References

ENTRY = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*$")
_AGENTS: OrderedDict[str, Any] = OrderedDict()  # one object per process and settings: a model is loaded once
PYTHON_AGENTS = 8  # such objects kept in one process, the least recently used dropped first


def check_python_settings(out: dict, say: Callable[[str], "AgentError"], base_dir: Optional[Path],
                          check_files: bool) -> None:
    """Validate (and complete) a python agent's settings: the entry's form, the import folder, the batch."""
    entry = out.get("entry")
    if not entry:
        raise say("a python agent needs an entry: --entry package.module:factory")
    if not ENTRY.match(entry):
        raise say(f"entry {entry!r} must look like package.module:factory")
    if out["path"] is None and base_dir is not None:
        out["path"] = str(base_dir.resolve())
    if out["path"] is not None and check_files and not Path(out["path"]).is_dir():
        raise say(f"path {out['path']} is not a folder (it is put on sys.path to import {entry})")
    if not 1 <= out["batch"] <= 64:
        raise say(f"batch must be between 1 and 64, got {out['batch']}")
    try:
        json.dumps(out["options"])
    except (TypeError, ValueError) as e:
        raise say(f"options must be plain values (numbers, strings, lists, tables): {e}") from None


def load_entry(entry: str, path: Optional[str] = None) -> Callable[..., Any]:
    """The callable named by ``package.module:attr`` (imported with ``path`` first on sys.path); AgentFailed
    saying what is missing otherwise."""
    module_name, _, attr = entry.partition(":")
    if path and path not in sys.path:
        sys.path.insert(0, path)
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as e:
        where = f" (looked in {path} and the installed packages)" if path else ""
        raise AgentFailed(f"entry {entry!r}: cannot import {module_name}: {e}{where}") from None
    except Exception as e:  # noqa: BLE001 - the researcher's module raised while importing
        raise AgentFailed(f"entry {entry!r}: importing {module_name} raised {type(e).__name__}: {e}") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise AgentFailed(f"entry {entry!r}: {module_name} has no {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise AgentFailed(f"entry {entry!r}: {attr} is not callable (it should return the agent)")
    return obj


def make_agent(entry: str, options: dict, path: Optional[str] = None, batch: int = 1) -> Any:
    """``factory(**options)``, checked to have the methods the protocol asks for (``reset_batch``/``act_batch``
    too when ``batch`` > 1)."""
    factory = load_entry(entry, path)
    try:
        agent = factory(**options)
    except Exception as e:  # noqa: BLE001 - the researcher's factory
        raise AgentFailed(f"{entry}(**{options!r}) raised {type(e).__name__}: {e}") from None
    needs = ("reset", "act") + (("reset_batch", "act_batch") if batch > 1 else ())
    missing = [m for m in needs if not callable(getattr(agent, m, None))]
    if missing:
        why = " (batch > 1 needs reset_batch and act_batch)" if batch > 1 else ""
        raise AgentFailed(f"{entry} returned a {type(agent).__name__} without {', '.join(missing)}(){why}: see "
                          "evalapp/agents/protocol.py")
    return agent


def checked_action(step: int, action: Any) -> dict | AgentFailed:
    """``action`` if it is a valid MineRL action dict, else the failure naming the step and the key (the runner
    names the agent and the episode)."""
    try:
        validate(action)
    except ValueError as e:
        return AgentFailed(f"step {step}: {e}")
    return action


class PythonPolicy:
    """The rollout's policy for a python agent: B episodes through one researcher's object."""

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        s = spec.settings
        self.name, self.references, self.batch = spec.name, references, int(s["batch"])
        self.sees = bool(s["reference"])
        key = json.dumps([s["entry"], s["path"], s["options"], self.batch], sort_keys=True)
        from .loaded import kept

        self.agent = kept(_AGENTS, key, lambda: make_agent(s["entry"], dict(s["options"]), s["path"], self.batch),
                          PYTHON_AGENTS)
        self.step = 0

    def _call(self, method: str, *args: Any) -> Any:
        try:
            return getattr(self.agent, method)(*args)
        except Exception as e:  # noqa: BLE001 - the researcher's code: it fails its episodes, not the rollout
            raise AgentFailed(f"step {self.step}: {method}() raised "
                              f"{type(e).__name__}: {e}") from None

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        refs = [self.references.frames(e.task) if self.sees and self.references is not None else None
                for e in episodes]
        self.step = 0
        if self.batch > 1:
            self._call("reset_batch", [e.task for e in episodes], refs)
        else:
            self._call("reset", episodes[0].task, refs[0])

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list:
        if self.batch > 1:
            got = self._call("act_batch", list(observations))
            if not isinstance(got, (list, tuple)) or len(got) != len(observations):
                raise AgentFailed(f"step {self.step}: act_batch() must return a list of "
                                  f"{len(observations)} actions, got {type(got).__name__}"
                                  f"{f' of {len(got)}' if isinstance(got, (list, tuple)) else ''}")
        else:
            got = [self._call("act", observations[0])]
        out = [checked_action(self.step, a) for a in got]
        self.step += 1
        return out

    def close(self) -> None:
        """Nothing to release: the object stays for the process's next episode."""
