"""`evalapp sim ...`: record an episode to MP4, draw a contact sheet of every task, benchmark the world."""
from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from ..agents.episodes import POLICIES
from .params import WholeNumber

if TYPE_CHECKING:
    from ..sim.env import SimEnv
    from ..sim.tasks.base import Task


def _size(value: str) -> tuple[int, int]:
    from ..errors import InvalidInput
    from ..names import whole_number  # ASCII digits only: int() would take "٣٢٠x١٨٠"

    try:
        w, h = (whole_number(v, "size") for v in value.lower().split("x"))
    except (ValueError, InvalidInput):
        raise click.BadParameter(f"{value!r} is not WIDTHxHEIGHT (e.g. 640x360)") from None
    if not (16 <= w <= 1920 and 16 <= h <= 1080):
        raise click.BadParameter(f"{value!r}: width and height must lie in 16..1920 x 16..1080")
    return w, h


def _task(task_id: str) -> Task:
    from ..sim.tasks import get_task
    try:
        return get_task(task_id)
    except ValueError as e:  # an unknown name is exit 1 with a "did you mean", as in every other command
        raise click.ClickException(f"--task: {e}") from None


def _out_path(out: str | None, suffix: str) -> Path | None:
    if out is None:
        return None
    p = Path(out)
    if p.suffix.lower() != suffix:
        raise click.BadParameter(f"{out}: the file name must end in {suffix}", param_hint="--out")
    if not p.parent.exists():
        raise click.BadParameter(f"{out}: the folder {p.parent} does not exist", param_hint="--out")
    return p


@click.group("sim", help="The embedded SkillForge world: record episodes, draw a contact sheet, benchmark.\n\n"
                         "Example: evalapp sim record --task collect_wood --policy scripted --seed 0 --out wood.mp4")
def sim_group() -> None:
    pass


@sim_group.command("record", help="Play one episode of a task and write it as an H.264 MP4 (20 fps).\n\n"
                                  "Example: evalapp sim record --task collect_wood --policy scripted --seed 0 "
                                  "--steps 600 --out wood.mp4 --json")
@click.option("--task", "task_id", required=True, help="SkillForge task id, e.g. collect_wood.")
@click.option("--policy", type=click.Choice(POLICIES), default="scripted", show_default=True)
@click.option("--seed", type=WholeNumber(), default=0, show_default=True)
@click.option("--steps", type=WholeNumber(1, 12000), default=600, show_default=True)
@click.option("--out", default=None, help="MP4 file to write (omit to only play and score).")
@click.option("--size", default="640x360", show_default=True, help="Frame size WIDTHxHEIGHT.")
@click.option("--json", "as_json", is_flag=True, help='Print {"task", "seed", "steps", "level", "max_level", "success"}.')
def record_cmd(task_id: str, policy: str, seed: int, steps: int, out: str | None, size: str, as_json: bool) -> None:
    _task(task_id)
    path = _out_path(out, ".mp4")
    w, h = _size(size)
    from ..agents.episodes import play
    writer = _Mp4(path, w, h) if path is not None else None
    try:
        ep = play(task_id, policy, seed, steps, (w, h), on_frame=writer.write if writer else None)
    except ValueError as e:          # e.g. no scripted expert for this task
        raise click.ClickException(str(e)) from None
    finally:
        if writer is not None:
            writer.close()
    s = ep.summary()
    if as_json:
        click.echo(json.dumps(s))
    else:
        click.echo(f"{task_id} seed {seed} ({policy}): level {s['level']}/{s['max_level']}, "
                   f"success {s['success']}, {s['steps']} steps" + (f" -> {path}" if path else ""))


class _Mp4:
    """H.264 yuv420p at 20 fps with faststart (plays in Chromium), written with PyAV."""

    def __init__(self, path: Path, w: int, h: int):
        import av
        self.c = av.open(str(path), "w", options={"movflags": "faststart"})
        self.s = self.c.add_stream("h264", rate=20)
        self.s.width, self.s.height = w - w % 2, h - h % 2
        self.s.pix_fmt = "yuv420p"
        self.s.options = {"crf": "23", "preset": "veryfast"}

    def write(self, frame: np.ndarray) -> None:
        import av
        f = frame[: self.s.height, : self.s.width]
        for pkt in self.s.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(f), format="rgb24")):
            self.c.mux(pkt)

    def close(self) -> None:
        for pkt in self.s.encode():
            self.c.mux(pkt)
        self.c.close()


def contact_sheet(task_ids: Iterable[str] | None = None, seed: int = 0, at_step: int = 60,
                  tile: tuple[int, int] = (320, 180), cols: int = 4) -> np.ndarray:
    """One frame of each task (after ``at_step`` steps of its scripted expert, or the first frame when it
    has none) with its id written on it; returns the RGB sheet.

    A sheet shows what a task looks like, not its aftermath: an expert that reaches the top level before
    ``at_step`` is filmed one step before it does (e.g. the bed placed, not the screen faded in sleep). The world
    is deterministic, so the episode is simply replayed to that step."""
    import cv2
    from ..sim.tasks import TASKS
    ids = sorted(TASKS) if task_ids is None else list(task_ids)
    tiles = []
    for tid in ids:
        env, top = _play_expert(tid, seed, at_step, tile)
        if top is not None:  # replay to the step before the top level
            env, _ = _play_expert(tid, seed, top - 1, tile)
        frame = env.render((640, 360))
        frame = cv2.resize(frame, tile, interpolation=cv2.INTER_AREA)
        cv2.rectangle(frame, (0, 0), (tile[0], 18), (0, 0, 0), -1)
        cv2.putText(frame, tid, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(frame)
    while len(tiles) % cols:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.concatenate(tiles[i:i + cols], 1) for i in range(0, len(tiles), cols)]
    return np.concatenate(rows, 0)


def _play_expert(tid: str, seed: int, steps: int, size: tuple[int, int]) -> tuple[SimEnv, int | None]:
    """A fresh episode of ``tid`` after up to ``steps`` steps of its scripted expert (none: the first frame),
    stopping at the top level; returns (env, the step that reached the top level or None)."""
    from ..agents.episodes import Step, run_players
    from ..sim.env import make_env
    from ..sim.experts import EXPERTS, make_expert

    env = make_env(tid, seed=seed, render_size=size)
    obs, info = env.reset()
    top: list[int] = []
    if tid in EXPERTS and steps > 0:
        ex = make_expert(tid)
        ex.reset(env)

        def after(s: Step) -> bool:
            if s.info["level"] >= s.info["max_level"]:
                top.append(s.t + 1)
            return bool(top)

        run_players([env], [ex], steps, [obs], [info], after)
    return env, top[0] if top else None


@sim_group.command("sheet", help="Draw one frame of every implemented task on a contact sheet (PNG).\n\n"
                                 "Example: evalapp sim sheet --out sheet.png")
@click.option("--out", required=True, help="PNG file to write.")
@click.option("--seed", type=WholeNumber(), default=0, show_default=True)
@click.option("--at-step", type=WholeNumber(0, 600), default=60, show_default=True,
              help="Steps of the scripted expert before the frame is taken.")
@click.option("--task", "tasks", multiple=True, help="Only these tasks (repeatable).")
def sheet_cmd(out: str, seed: int, at_step: int, tasks: tuple[str, ...]) -> None:
    path = _out_path(out, ".png")
    for t in tasks:
        _task(t)
    import cv2
    sheet = contact_sheet(tasks or None, seed, at_step)
    if not cv2.imwrite(str(path), sheet[..., ::-1]):
        raise click.ClickException(f"{out}: could not write the PNG")
    click.echo(f"wrote {path} ({sheet.shape[1]}x{sheet.shape[0]})")


@sim_group.command("bench", help="Steps per second at 640x360 and on the 128x128 fast path.\n\n"
                                 "Example: evalapp sim bench --steps 400")
@click.option("--steps", type=WholeNumber(20, 100000), default=400, show_default=True)
@click.option("--task", "task_id", default="collect_wood", show_default=True)
@click.option("--json", "as_json", is_flag=True)
def bench_cmd(steps: int, task_id: str, as_json: bool) -> None:
    _task(task_id)
    from ..sim.bench import format_bench, run_bench
    r = run_bench(task_id, steps)
    click.echo(json.dumps(r) if as_json else format_bench(r))
