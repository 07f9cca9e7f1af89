"""`evalapp export rollouts --format minestudio`: the rollout videos with their actions as MineStudio v2 attempts.

One run folder ``<out>/evalapp-rollouts/`` holds an attempt ``video-<id>`` per rollout video that has actions
(rollouts made before actions were kept have none: they are listed, not written). The run is written under a
hidden temporary name and renamed when complete, so an interrupted export leaves no half run behind.
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from ..errors import Conflict, InvalidInput
from ..formats.minestudio_export import write_attempt
from ..formats.trajectory import Trajectory
from ..store.db import Database
from ..store.video_actions import rollout_videos

RUN_ID = "evalapp-rollouts"


@dataclass
class TrajectoryExport:
    run_dir: Path
    written: list[str] = field(default_factory=list)  # attempt ids
    without_actions: list[int] = field(default_factory=list)  # video ids

    def summary(self) -> str:
        line = f"wrote {len(self.written)} MineStudio v2 attempts to {self.run_dir}"
        if self.without_actions:
            ids = ", ".join(map(str, self.without_actions[:20])) + (" ..." if len(self.without_actions) > 20 else "")
            line += (f"; {len(self.without_actions)} rollout videos have no actions (made before actions were kept;"
                     f" `evalapp rollout --force` remakes them): {ids}")
        return line


def export_rollouts_minestudio(db: Database, video_dir: str | Path, out: str | Path, agent: Optional[str] = None,
                               task: Optional[str] = None) -> TrajectoryExport:
    out = Path(out)
    run_dir = out / RUN_ID
    if run_dir.exists():
        raise Conflict(f"{run_dir} already exists: export to another --out folder or remove it first")
    videos = rollout_videos(db, agent=agent, task=task)
    acted = [v for v in videos if v.actions is not None]
    if not acted:
        which = " ".join(x for x in (f"of agent {agent!r}" if agent else "", f"of task {task!r}" if task else "") if x)
        raise InvalidInput(f"no rollout videos {which + ' ' if which else ''}with actions to export"
                           + (f" ({len(videos)} without actions, made before actions were kept)" if videos else ""))
    report = TrajectoryExport(run_dir, without_actions=[v.video_id for v in videos if v.actions is None])
    tmp = out / f".{RUN_ID}.partial"
    if tmp.exists():
        shutil.rmtree(tmp)  # what an interrupted export of ours left
    try:
        tmp.mkdir(parents=True)
        for case_id, v in enumerate(acted):
            attempt_id = f"video-{v.video_id}"
            write_attempt(tmp, RUN_ID, attempt_id, case_id, v, Trajectory(*v.actions), Path(video_dir) / v.path)
            report.written.append(attempt_id)
        os.replace(tmp, run_dir)
    except OSError as e:  # a full disk, a folder we may not write, a stored file gone: said, not a traceback
        shutil.rmtree(tmp, ignore_errors=True)
        raise InvalidInput(f"cannot write the export to {out}: {e.strerror or e}"
                           + (f" ({e.filename})" if e.filename else "")) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return report
