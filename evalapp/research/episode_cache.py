"""The episodes an evaluation has finished, on disk, so that ``evalapp evaluate-agents --out DIR`` resumes.

A held-out evaluation of the three agents on all 30 tasks is about 1,600 episodes of 600 steps: hours on two cores,
longer than one sitting. Every finished episode is appended to ``DIR/episodes.jsonl`` (one line: its key and its
levels and selected slots), and a rerun with the same ``--out`` plays only the episodes not in it. An episode's key
is everything its result depends on: the agent (its name, settings, and the checkpoint's SHA-256), the regime,
steps and reference length, the task and world, the reference it was given, and the condition scale. Each episode
has its own sampler seeded by its world (``evaluate._play_batch``), so an episode's result does not depend on
which others shared its batch, and a cached one is the one a rerun would play. The code is not in the key: after
changing the world, the tasks or the agents' code, start from a fresh ``--out``.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    from ..agents.registry import AgentSpec

FILE = "episodes.jsonl"


def _file_sha(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class EpisodeCache:
    """Finished episodes by key, read from ``folder/episodes.jsonl`` and appended to as episodes finish (``None``:
    nothing kept)."""

    def __init__(self, folder: Optional[Path]) -> None:
        self.path = None if folder is None else Path(folder) / FILE
        self._done: dict[str, dict] = {}
        self._agents: dict[str, str] = {}
        if self.path is not None and self.path.is_file():
            for line in self.path.read_text().splitlines():
                try:
                    row = json.loads(line)
                    self._done[row["key"]] = row["result"]
                except (ValueError, KeyError, TypeError):
                    continue  # a line cut short by an interruption: that episode is played again

    def __len__(self) -> int:
        return len(self._done)

    def agent(self, spec: AgentSpec) -> str:
        """What identifies the agent: its name, settings and (groot kind) the checkpoint's contents."""
        if spec.name not in self._agents:
            ident = {"name": spec.name, "kind": spec.kind, "settings": spec.settings}
            if spec.kind == "groot":
                ident["checkpoint_sha256"] = _file_sha(spec.settings["checkpoint"])
            self._agents[spec.name] = json.dumps(ident, sort_keys=True, default=str)
        return self._agents[spec.name]

    def key(self, spec: AgentSpec, episode: dict) -> str:
        return hashlib.sha256((self.agent(spec) + json.dumps(episode, sort_keys=True)).encode()).hexdigest()

    def get(self, key: str) -> Optional[dict]:
        return self._done.get(key)

    def put(self, key: str, result: dict) -> None:
        self._done[key] = result
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a+b") as f:
            # after an interruption mid-line, the next line starts on a line of its own
            cut = False
            if f.seek(0, 2) > 0:
                f.seek(-1, 2)
                cut = f.read(1) != b"\n"
            f.write((b"\n" if cut else b"") + json.dumps({"key": key, "result": result}).encode() + b"\n")
