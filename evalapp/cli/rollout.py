"""The rollout commands (loaded by the ``evalapp`` group when asked for, ``LAZY_COMMANDS``):

``evalapp rollout``            make agents' videos on SkillForge tasks in the embedded world
``evalapp worker``             run the rollout jobs started from the admin page
``evalapp agents add``         register an agent (a GROOT checkpoint, a random agent with other settings ...)
``evalapp references ...``     list / make / import the reference and bias videos GROOT is conditioned on

Thin wrappers: the work is in :mod:`evalapp.rollout.execute`, ``evalapp.rollout.jobs``, ``.agents`` and
``.references``.
"""
from __future__ import annotations

import queue
import sys
import threading
from pathlib import Path
from typing import Optional

import click

from groot.errors import GrootError

from ..agents.failures import AgentFailed
from ..config import references_dir
from ..errors import EvalappError
from ..agents.registry import KIND, RUNNABLE, AgentError
from .instance import _cfg, _db
from .params import DecimalNumber, KeyValue, WholeNumber


BACKENDS = ["local", "embedded", "ray"]


def _backend(name: str) -> str:
    return "local" if name == "embedded" else name  # "embedded": this option's earlier name for local


def _ctx_parts(ctx: click.Context):
    """(database, VIDEO_DIR, references folder) of this invocation's instance."""
    cfg = _cfg(ctx)
    return _db(ctx), Path(cfg["VIDEO_DIR"]), references_dir(cfg)


class _Progress:
    """A click progress bar (with ETA) over episodes, created once the plan is known. The rollout puts its reports
    into ``events`` (a plain queue: the rollout's code never calls back into the command) and a thread of the
    command's draws them; :meth:`close` draws what is left and ends the bar."""

    def __init__(self, quiet: bool):
        self.quiet, self.bar, self.frames = quiet, None, 0
        self.events: queue.SimpleQueue = queue.SimpleQueue()
        self._drawer = threading.Thread(target=self._draw, name="rollout-progress", daemon=True)
        self._drawer.start()

    def _draw(self) -> None:
        while (report := self.events.get()) is not None:
            self.show(*report)

    def show(self, n: int, info: Optional[dict]) -> None:
        if n == 0 and info is not None and "todo" in info:
            if info["skipped"]:
                click.echo(f"{info['skipped']} of {info['planned']} videos already present: skipped", err=True)
            if info["todo"] and not self.quiet:
                self.bar = click.progressbar(length=info["todo"], label="episodes", show_eta=True, show_pos=True,
                                             file=sys.stderr, item_show_func=lambda _: f"{self.frames} frames")
                self.bar.render_progress()
            return
        if info is not None:
            self.frames += int(info.get("frames", 0))
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        self.events.put(None)
        self._drawer.join()
        if self.bar is not None:
            self.bar.render_finish()


@click.command("rollout", epilog="Example: evalapp rollout --agents scripted,random --tasks group:collect "
                                 "--episodes 10 --steps 600 --workers 2")
@click.option("--agents", "agents_text", required=True,
              help="Comma-separated agent names (built-in: GROOT, VPT(bc), STEVE-1(visual), scripted, random, noop; "
                   "or agents added with `evalapp agents add` (groot, python, remote ...) / --agent-file).")
@click.option("--agent-file", "agent_files", multiple=True, type=click.Path(dir_okay=False, path_type=Path),
              help="TOML/JSON settings file defining agents (registered, then usable in --agents). Repeatable.")
@click.option("--tasks", "tasks_text", default="all", show_default=True,
              help="all | group:G | comma-separated task ids (tasks the embedded world implements).")
@click.option("--episodes", default=10, show_default=True, type=WholeNumber(1, 1000),
              help="Videos per agent and task (the paper: 10).")
@click.option("--steps", default=600, show_default=True, type=WholeNumber(1, 100_000),
              help="Frames per video at 20 fps (the paper: 600 = 30 s).")
@click.option("--seed", default=0, show_default=True, type=WholeNumber(0, 2**31 - 1),
              help="Base seed: episode k of a task gets the same world for every agent.")
@click.option("--workers", default=1, show_default=True, type=WholeNumber(1, 64), help="Worker processes.")
@click.option("--backend", default="local", show_default=True, type=click.Choice(BACKENDS),
              help="Where episodes of the embedded world run: local = --workers processes here (embedded: the same); "
                   "ray = one Ray task per unit on the cluster at --address (docs/deploy.md).")
@click.option("--address", default=None, help="ray: the cluster (auto, host:6379, ray://host:10001); "
                                              "default: start a local Ray.")
@click.option("--size", default="640x360", show_default=True,
              help="Render size WxH (even numbers). Videos are always stored as 640x360 (the serving format): "
                   "frames of another size are scaled into it. The admin page's jobs render at 640x360 only.")
@click.option("--force", is_flag=True, help="Remake videos that already exist.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.pass_context
def rollout_cmd(ctx: click.Context, agents_text: str, agent_files: tuple[Path, ...], tasks_text: str, episodes: int,
                steps: int, seed: int, workers: int, backend: str, address: Optional[str], size: str, force: bool,
                quiet: bool) -> None:
    """Run agents on SkillForge tasks in the embedded world and register the H.264 videos.

    Each video is registered with its agent, task, world seed, episode index, programmatic rubric
    level and success. Rerunning skips what exists (use --force to remake); an interrupted run
    leaves no half video and resumes where it stopped. An episode its agent fails (a python agent's bad
    action, a remote agent that stops answering) is named and not kept; the others go on; exit status 1.
    """
    from ..agents.registry import AgentError, load_agent_file, resolve_agents, save_agent
    from ..rollout.execute import make_references, plan_rollout, run_plan
    from ..rollout.jobs import plan_length_warning
    from ..rollout.runner import resolve_tasks
    from ..media.writer import parse_size

    db, video_dir, refs = _ctx_parts(ctx)
    try:
        for f in agent_files:
            for spec in load_agent_file(f):
                save_agent(db, spec, replace=True)
                click.echo(f"agent {spec.name!r} ({spec.kind}) from {f}", err=True)
        specs = resolve_agents(db, [a.strip() for a in agents_text.split(",") if a.strip()])
        if not specs:
            raise AgentError("--agents: no agent names given")
        tasks = resolve_tasks(tasks_text)
        wh = parse_size(size)
    except ValueError as e:  # parse_size's; the agent and task errors are EvalappErrors the group reports
        raise click.ClickException(f"--size: {e}") from None
    click.echo(f"rollout: {len(specs)} agents x {len(tasks)} tasks x {episodes} episodes of {steps} steps "
               f"rendered at {wh[0]}x{wh[1]}, {workers} worker{'s' if workers > 1 else ''}", err=True)
    bar = _Progress(quiet)
    try:  # plan (one read of the store) -> references -> run and register
        plan = plan_rollout(db, specs, tasks, episodes, steps, seed, wh, force)
        warning = plan_length_warning(plan)
        if warning:
            click.echo(f"Warning: {warning}", err=True)
        summary = run_plan(plan, db, video_dir, make_references(plan, refs), workers, _backend(backend), address,
                           progress=bar.events.put)
    except (EvalappError, GrootError, ValueError) as e:  # e.g. tasks not in the database, a bad reference
        raise click.ClickException(str(e)) from None
    finally:
        bar.close()
    click.echo(summary.text())
    if summary.failed:  # the others' videos are stored; a rerun retries only what is missing
        raise click.ClickException(f"{len(summary.failed)} episode{'s' if len(summary.failed) != 1 else ''} failed "
                                   f"(the other videos are stored; rerun to retry them):\n{summary.failures()}")


@click.command("worker", epilog="Example: evalapp worker --poll 2")
@click.option("--poll", default=2.0, show_default=True, type=DecimalNumber(0.1, 3600), help="Seconds between polls.")
@click.option("--once", is_flag=True, help="Run the jobs queued now, then exit.")
@click.option("--parent-pid", type=WholeNumber(), default=None, hidden=True, help="Exit when this process is gone.")
@click.option("--backend", default="local", show_default=True, type=click.Choice(BACKENDS),
              help="Where the jobs' episodes run (as `evalapp rollout --backend`).")
@click.option("--address", default=None, help="ray: the cluster to submit to (default: start a local Ray).")
@click.pass_context
def worker_cmd(ctx: click.Context, poll: float, once: bool, parent_pid: Optional[int], backend: str,
               address: Optional[str]) -> None:
    """Run rollout jobs started from the admin page (and resume those a stopped worker left running)."""
    from ..rollout.jobs import run_worker

    db, video_dir, refs = _ctx_parts(ctx)
    try:
        n = run_worker(db, video_dir, refs, poll_s=poll, once=once, parent_pid=parent_pid, backend=_backend(backend),
                       address=address,
                       log=lambda m: click.echo(m, err=True))
    except KeyboardInterrupt:
        click.echo("worker stopped", err=True)
        return
    click.echo(f"worker ran {n} job{'s' if n != 1 else ''}")


@click.command("add", epilog="Examples: evalapp agents add GROOT --kind groot --checkpoint ckpt/groot_small.pt "
                             "--cond-scale 1.5  |  evalapp agents add mine --kind python --entry mypkg.agent:make "
                             "--option hidden=64  |  evalapp agents add far --kind remote --url http://gpu1:8765  |  "
                             "evalapp agents add --file my_agents.toml")
@click.argument("name", required=False)
@click.option("--kind", type=click.Choice(list(RUNNABLE)), default=None,
              help="What acts: " + "; ".join(f"{k}: {KIND[k].about}" for k in RUNNABLE) + ".")
@click.option("--checkpoint", type=click.Path(dir_okay=False, path_type=Path), default=None, help="groot: checkpoint file.")
@click.option("--cond-scale", type=DecimalNumber(0, 100), default=None, help="groot: condition scale lambda (default 1.5; 0 = off).")
@click.option("--temperature", type=DecimalNumber(0, 100, lo_open=True), default=None, help="groot: sampling temperature.")
@click.option("--batch", type=WholeNumber(), default=None,
              help="groot: episodes per batched forward (default 8); python: episodes per act_batch (default 1).")
@click.option("--device", default=None, help="groot: torch device (default cpu).")
@click.option("--entry", default=None, help="python: package.module:factory (imported from the current folder or an "
                                            "installed package; evalapp/agents/protocol.py).")
@click.option("--option", "options", multiple=True, type=KeyValue(),
              help="python: a keyword argument of the factory, KEY=VALUE (a TOML value: 64, 0.5, true, \"text\"). "
                   "Repeatable.")
@click.option("--url", default=None, help="remote: the agent server, http://host:port (evalapp agent-serve).")
@click.option("--set", "extra", multiple=True, type=KeyValue(),
              help="Any other setting of the kind, KEY=VALUE (remote: timeout=5, retries=1, frame=raw; python, "
                   "remote: reference=false). Repeatable.")
@click.option("--file", "file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A TOML/JSON settings file with one or more agents.")
@click.option("--replace", is_flag=True, help="Overwrite an existing agent of that name.")
@click.pass_context
def agents_add_cmd(ctx: click.Context, name: Optional[str], kind: Optional[str], checkpoint: Optional[Path],
                   cond_scale: Optional[float], temperature: Optional[float], batch: Optional[int],
                   device: Optional[str], entry: Optional[str], options: tuple, url: Optional[str], extra: tuple,
                   file: Optional[Path], replace: bool) -> None:
    """Register an agent that rollouts can run (from options or a settings file).

    A python agent's entry is imported now (a missing module or factory is an error here, not in the rollout);
    its folder (the current one) is stored, so a worker started elsewhere imports the same code."""
    from ..agents.registry import load_agent_file, make_spec, save_agent

    db, _, _ = _ctx_parts(ctx)
    if file is not None:
        if name or kind:
            raise AgentError("give either --file or NAME --kind ..., not both")
        specs = load_agent_file(file)
    else:
        if not name or not kind:
            raise AgentError("give NAME and --kind (or --file FILE)")
        settings = {k: v for k, v in (("checkpoint", str(checkpoint) if checkpoint else None),
                                      ("cond_scale", cond_scale), ("temperature", temperature),
                                      ("batch", batch), ("device", device), ("entry", entry), ("url", url),
                                      ("options", dict(options) if options else None)) if v is not None}
        settings.update(dict(extra))
        specs = [make_spec(name, kind, settings, where="evalapp agents add", base_dir=Path.cwd())]
    for spec in specs:
        on_add = KIND[spec.kind].on_add
        try:
            if on_add is not None:
                on_add(spec.settings)
        except AgentFailed as e:
            raise AgentError(f"agent {spec.name!r}: {e}") from None
        save_agent(db, spec, replace=replace)
        click.echo(f"agent {spec.name!r}: kind {spec.kind}, settings {spec.settings}")


@click.group("references")
def references_group() -> None:
    """Reference videos GROOT is conditioned on (one per task) and the free-travel bias video."""


@references_group.command("list")
@click.pass_context
def references_list_cmd(ctx: click.Context) -> None:
    """List the stored reference videos (origin, biome, seed, frames)."""
    from ..agents.references import References

    _, _, refs = _ctx_parts(ctx)
    rows = References(refs).list()
    if not rows:
        click.echo("(none yet: they are made on the first GROOT rollout, or with `evalapp references make`)")
    for r in rows:
        click.echo(f"{r['key']:<34} {r.get('origin', ''):<9} biome={r.get('biome', '-')} seed={r.get('seed', '-')} "
                   f"level={r.get('level', '-')} frames={r.get('frames')} {r['file']}")


@references_group.command("make", epilog="Example: evalapp references make --tasks collect_wood,collect_dirt")
@click.option("--tasks", "tasks_text", default="all", show_default=True, help="all | group:G | ids.")
@click.option("--force", is_flag=True, help="Remake existing ones (imported ones too).")
@click.pass_context
def references_make_cmd(ctx: click.Context, tasks_text: str, force: bool) -> None:
    """Make the reference videos by the scripted experts (another biome or seed) and the bias video."""
    from ..agents.references import BIAS, References
    from ..rollout.runner import resolve_tasks

    _, _, folder = _ctx_parts(ctx)
    refs = References(folder)
    for key in [*resolve_tasks(tasks_text), BIAS]:
        if force or not refs.exists(key):
            e = refs.make(key)
            click.echo(f"{key}: made ({e.get('biome')}, seed {e.get('seed')}, level {e.get('level')})")
        else:
            click.echo(f"{key}: present")


@references_group.command("import", epilog="Example: evalapp references import my_wood.mp4 --task collect_wood")
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--task", "task_id", default=None, help="The task this video shows.")
@click.option("--bias", is_flag=True, help="It is the free-travel bias video.")
@click.pass_context
def references_import_cmd(ctx: click.Context, file: Path, task_id: Optional[str], bias: bool) -> None:
    """Replace a task's reference video (or the bias video) by your own (first 128 frames used)."""
    from ..agents.references import BIAS, References

    if bool(task_id) == bool(bias):
        raise click.ClickException("give exactly one of --task ID or --bias")
    _, _, folder = _ctx_parts(ctx)
    e = References(folder).import_video(BIAS if bias else task_id, file)
    click.echo(f"{BIAS if bias else task_id}: imported {file} ({e['frames']} frames, {e['width']}x{e['height']})")
