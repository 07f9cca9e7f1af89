"""``evalapp evaluate-agents`` and ``evalapp dataset``: the research commands (evalapp/research)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable, Optional

import click

from ..errors import InvalidInput
from ..agents.references import SEARCH_STEPS
from ..names import decimal_number
from ..research.dataset import DEFAULT_SIZE, MAX_NOISE_DEG, SLIP_WINDOW
from ..research.dataset import REGIMES as DATASET_REGIMES
from ..research.evaluate import AGENTS, REGIMES, SWEEP
from .params import DecimalNumber, WholeNumber


def _pairs(text: str) -> tuple[tuple[str, str], ...]:
    out = []
    for item in filter(None, (x.strip() for x in text.split(","))):
        a, plus, b = item.partition("+")
        if not plus or not a or not b:
            raise click.BadParameter(f"{item!r}: write a pair as TASK+TASK", param_hint="--compose")
        out.append((a.strip(), b.strip()))
    return tuple(out)


def _named(items: tuple[str, ...], flag: str, example: str, value: Callable[[str], object]) -> dict:
    """NAME=VALUE options (``--checkpoint``, ``--cond-scale``): {name: value(text)}, a one-line error otherwise."""
    out = {}
    for item in items:
        name, eq, text = item.partition("=")
        try:
            if not eq or not name or not text:
                raise InvalidInput("missing NAME=")
            out[name] = value(text)
        except InvalidInput as e:
            raise click.BadParameter(f"{item!r}: write {example} ({e})", param_hint=flag) from None
    return out


def _checkpoints(items: tuple[str, ...]) -> dict[str, str]:
    return _named(items, "--checkpoint", "NAME=FILE, e.g. GROOT=run.pt", str)


def _cond_scales(items: tuple[str, ...]) -> dict[str, float]:
    return _named(items, "--cond-scale", "NAME=LAMBDA, e.g. GROOT=1.0",
                  lambda text: decimal_number(text, "a condition scale", 0, 100))


def _temperatures(items: tuple[str, ...]) -> dict[str, float]:
    return _named(items, "--temperature", "NAME=T, e.g. GROOT=0.5",
                  lambda text: decimal_number(text, "a sampling temperature", 0, 10))


@click.command("evaluate-agents", epilog="Example: evalapp evaluate-agents --episodes 2 --tasks group:collect "
               "--steps 200 --out /tmp/eval")
@click.option("--regime", type=click.Choice(REGIMES), default="groups", show_default=True,
              help="groups: every task from its group start in the rollouts' own worlds (the arena's episodes); "
                   "shared-start: the one start of 10 tasks the shipped weights were trained in (where their claims "
                   "were measured).")
@click.option("--tasks", default="all", show_default=True,
              help="all, group:G or comma-separated task ids (shared-start regime: all or shared = its 10 tasks).")
@click.option("--episodes", default=10, show_default=True, type=WholeNumber(1), help="Worlds per task.")
@click.option("--steps", default=300, show_default=True, type=WholeNumber(1), help="Steps per episode.")
@click.option("--seed", default=0, show_default=True, type=WholeNumber(), help="Base seed of the evaluation worlds.")
@click.option("--refs-per-task", default=10, show_default=True, type=WholeNumber(1),
              help="Reference videos per task (episode k is given reference k mod this; all go into the goal space).")
@click.option("--ref-steps", default=SEARCH_STEPS, show_default=True, type=WholeNumber(1),
              help="Most steps an expert gets to show its task in a reference video.")
@click.option("--lambdas", default=",".join(map(str, SWEEP)), show_default=True,
              help="Condition scales of GROOT's sweep.")
@click.option("--compose", default="", help="Task pairs for composed references, A+B,C+D (default: consecutive "
              "pairs of --tasks).")
@click.option("--tv-steps", default=100, show_default=True, type=WholeNumber(1),
              help="Steps of the goal-TV measurement (button distributions under two tasks' references).")
@click.option("--agents", default=",".join(AGENTS), show_default=True, help="Built-in agents to evaluate.")
@click.option("--checkpoint", "checkpoints", multiple=True,
              help="NAME=FILE: evaluate this checkpoint as agent NAME (e.g. GROOT=run.pt); repeatable.")
@click.option("--matrix", "matrix_agents", default=None,
              help="Agents whose whole goal-following matrix is played (comma-separated; default: every groot-kind "
                   "one); the others play their task's own reference only, which the tournament reads.")
@click.option("--cond-scale", "cond_scales", multiple=True,
              help="NAME=LAMBDA: agent NAME's condition scale (e.g. GROOT=1.0, chosen on validation worlds for a new "
                   "checkpoint); repeatable.")
@click.option("--temperature", "temperatures", multiple=True,
              help="NAME=T: agent NAME's sampling temperature on top of its checkpoint's own (0: the likeliest "
                   "action; chosen on validation worlds, as the condition scale is); repeatable.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for evaluation.json, the figures, the reference cache and the episodes played (a rerun "
                   "with the same --out resumes).")
@click.option("--json", "as_json", is_flag=True, help="Print the whole result as JSON.")
@click.option("--threads", default=1, show_default=True, type=WholeNumber(1), help="torch CPU threads.")
@click.option("--start-probe", is_flag=True,
              help="Only the start probe: a linear probe on the first frame and inventory of --episodes rollout "
                   "worlds per task tells each group's tasks apart how well (the groups of --tasks), from the group "
                   "starts and (to show that it can) from the tasks' own starts.")
def evaluate_cmd(regime: str, tasks: str, episodes: int, steps: int, seed: int, refs_per_task: int, ref_steps: int,
                 lambdas: str, compose: str, tv_steps: int, agents: str, checkpoints: tuple[str, ...],
                 matrix_agents: Optional[str], cond_scales: tuple[str, ...], temperatures: tuple[str, ...],
                 out: Optional[Path], as_json: bool, threads: int, start_probe: bool) -> None:
    """Goal-following matrices, programmatic tournament (Elo with VPT(bc) = 1500), condition-scale sweep, goal space
    and goal composition of the bundled agents, in worlds no training episode used: by default every task from its
    group start, as the rollouts play it; with --regime shared-start, the 10-task shared start."""
    if start_probe:
        _start_probe(tasks, episodes, seed, out, as_json)
        return
    import torch

    from ..sim.tasks.shared import SHARED_START_TASKS
    from ..research.evaluate import Settings, evaluate, resolve_specs

    torch.set_num_threads(threads)
    if regime == "shared-start" and tasks.strip() in ("all", "shared"):
        task_ids: tuple[str, ...] = SHARED_START_TASKS
    elif regime == "shared-start":
        task_ids = tuple(t.strip() for t in tasks.split(",") if t.strip())
    else:
        from ..rollout.runner import resolve_tasks

        task_ids = tuple(resolve_tasks(tasks))
    try:
        lams = tuple(decimal_number(x, "a condition scale", 0, 100) for x in lambdas.split(",") if x.strip())
    except InvalidInput as e:
        raise click.BadParameter(f"{lambdas!r}: a comma-separated list of numbers from 0 to 100 ({e})",
                                 param_hint="--lambdas") from None
    names = [a.strip() for a in agents.split(",") if a.strip()]
    matrix = None if matrix_agents is None else tuple(a.strip() for a in matrix_agents.split(",") if a.strip())
    if matrix is not None and (bad := [a for a in matrix if a not in names]):
        raise click.BadParameter(f"{', '.join(bad)}: not among --agents ({', '.join(names)})", param_hint="--matrix")
    settings = Settings(tuple(task_ids), episodes, steps, seed, refs_per_task, ref_steps, lams, _pairs(compose),
                        tv_steps, regime, matrix)
    specs = resolve_specs(names, _checkpoints(checkpoints), _cond_scales(cond_scales), _temperatures(temperatures))
    result = evaluate(specs, settings, out, log=lambda m: click.echo(m, err=True))
    if as_json:
        click.echo(json.dumps(result, indent=2))
    else:
        click.echo(summary(result))


def _start_probe(tasks: str, episodes: int, seed: int, out: Optional[Path], as_json: bool) -> None:
    from ..research.start_probe import start_probe
    from ..sim.tasks import SPECS
    from ..rollout.runner import resolve_tasks

    groups = list(dict.fromkeys(SPECS[t].group for t in resolve_tasks(tasks)))   # the groups of --tasks, in order
    log = lambda m: click.echo(m, err=True)  # noqa: E731
    result = {"group": start_probe(groups, episodes=episodes, base_seed=seed, start="group", log=log),
              "task": start_probe(groups, episodes=episodes, base_seed=seed, start="task", log=log)}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "start_probe.json").write_text(json.dumps(result, indent=2))
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo(f"start probe ({episodes} episodes a task; held-out accuracy of a linear probe, {'/'.join(result)} starts):")
    for g, r in result["group"].items():
        click.echo(f"  {g:<8} group start {r['accuracy']:.3f}  own starts {result['task'][g]['accuracy']:.3f}  "
                   f"chance {r['chance']:.3f}  {'MET' if r['margin'] <= 0.1 else 'NOT MET'} (<= chance + 0.10)")


def summary(result: dict) -> str:
    """The result as a few readable tables."""
    lines = []
    for name, gm in result.get("goal_following", {}).items():
        for group, m in (gm["groups"].items() if "groups" in gm else [("", gm)]):
            lines.append(f"goal following, {name}{' in the ' + group + ' start' if group else ''} "
                         "(rows: reference given, columns: rubric scored):")
            lines.append(" " * 32 + " ".join(f"{t[:8]:>8}" for t in m["cols"]))
            for t, row in zip(m["rows"], m["cells"]):
                lines.append(f"{t[:31]:<32}" + " ".join(f"{v:8.2f}" for v in row))
    if "tournament" in result:
        tr = result["tournament"]
        lines.append(f"tournament ({tr['pairs']} pairs; Elo anchored {tr['anchor']['agent']} = 1500):")
        for row in tr["leaderboard"]:
            lines.append(f"  {row['name']:<18} Elo {row['elo']:>7}  win rate {row['win_rate']}")
        for group, rates in tr.get("win_rates_by_group", {}).items():
            vs = rates.get("GROOT", {}).get("VPT(bc)")
            if vs is not None:
                lines.append(f"  GROOT against VPT(bc) in {group}: {vs}")
    for name, f in result.get("level_fraction", {}).items():
        lines.append(f"level as a share of the top rung, {name}: {f['mean']} ("
                     + ", ".join(f"{g} {v}" for g, v in f["by_group"].items()) + ")")
    for lam, v in result.get("lambda_sweep", {}).items():
        lines.append(f"GROOT lambda {lam}: mean level {v['mean']}")
    for name, c in result.get("tool_choice", {}).items():
        lines.append(f"tool held {name} (fraction of steps; tool tasks {c['tool_tasks']}): "
                     + ", ".join(f"{t} {v}" for t, v in c["per_task"].items()))
    for name, g in result.get("goal_tv", {}).items():
        lines.append(f"goal TV {name} ({' vs '.join(g['tasks'])}, {g['steps']} steps): {g['tv']:.3g}")
    for name, g in result.get("goal_space", {}).items():
        lines.append(f"goal space {name}: nearest-centroid accuracy {g['nc_accuracy']} (chance {g['chance']})")
    for c in result.get("composition", []):
        lines.append(f"composed {c['a']}+{c['b']}: {c['composed']}; given {c['a']}: {c['given_' + c['a']]}; "
                     f"given {c['b']}: {c['given_' + c['b']]}")
    for name, c in result.get("claims", {}).items():
        lines.append(f"claim {name}: {c['value']} (threshold {c.get('threshold', '> lambda 0')}) "
                     f"{'MET' if c['met'] else 'NOT MET'}")
    if result.get("figures"):
        lines.append("figures: " + ", ".join(result["figures"]))
    return "\n".join(lines)


@click.command("dataset", epilog="Example: evalapp dataset --out /tmp/groot-data --episodes-per-task 3 --steps 300")
@click.option("--out", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder for the episode folders (groot's format; do not commit it).")
@click.option("--episodes-per-task", default=3, show_default=True, type=WholeNumber(0))
@click.option("--steps", default=300, show_default=True, type=WholeNumber(2),
              help="Most steps per episode (an expert's episode stops 20 steps after its top rung).")
@click.option("--seed", default=0, show_default=True, type=WholeNumber(), help="Base seed of the dataset's world seeds.")
@click.option("--tasks", default="all", show_default=True, help="all | group:G | comma-separated task ids.")
@click.option("--travel", default=None, type=WholeNumber(0),
              help="Free-travel episodes (default 2 x episodes-per-task).")
@click.option("--random", "random_episodes", default=None, type=WholeNumber(0),
              help="Random-agent episodes (default 2 x episodes-per-task).")
@click.option("--size", default=DEFAULT_SIZE, show_default=True, type=WholeNumber(16, 640),
              help="Square frame size (the model's input: 128 for groot's small preset).")
@click.option("--workers", default=2, show_default=True, type=WholeNumber(1, 64))
@click.option("--regime", default="per-task", show_default=True, type=click.Choice(DATASET_REGIMES),
              help="per-task: each task in its own world; shared-start: the shared-start tasks from identical "
                   "starts (same seed, biome, inventory); both; groups: every task from its group's start, as the "
                   "arena plays it, with travel and random play from the six group starts; reference-start: each task "
                   "in its own world in the biome its generated references are filmed in.")
@click.option("--slips", default=0, show_default=True, type=WholeNumber(0, SLIP_WINDOW),
              help=f"Shared-start experts: this many times in the first {SLIP_WINDOW} steps the selected hotbar slot "
                   "is changed behind the expert's back (recorded as a null action) and the expert selects its "
                   "own again: recoveries for the policy to learn.")
@click.option("--camera-noise", "noise", default=0.0, show_default=True, type=DecimalNumber(0, MAX_NOISE_DEG),
              help="Expert episodes: Gaussian camera noise (degrees, s.d. per axis) on the steps that only look, "
                   "move the mouse or walk, executed by the world but not recorded (DART): the episode shows the "
                   "expert correcting drift.")
def dataset_cmd(out: Path, episodes_per_task: int, steps: int, seed: int, tasks: str, travel: Optional[int],
                random_episodes: Optional[int], size: int, workers: int, regime: str, slips: int,
                noise: float) -> None:
    """Make GROOT training episodes: scripted experts on every task with one, plus free travel and random play,
    in world seeds no evaluation episode uses."""
    from ..research.dataset import make_dataset
    from ..rollout.runner import resolve_tasks

    task_ids = resolve_tasks(tasks)  # an unknown task is a RolloutError: the evalapp group reports it

    def progress(m: dict) -> None:
        click.echo(f"{m['kind']:>6} {m['task'] or m['biome']:<32} seed {m['seed']:<10} {m['frames']:>4} frames "
                   f"level {m['level']}/{m['max_level']} {'success' if m['success'] else ''} ({m['seconds']} s)",
                   err=True)

    try:
        summary = make_dataset(out, task_ids, episodes_per_task, steps, seed, travel, random_episodes, workers,
                               size, progress=progress, regime=regime, slips=slips, noise=noise)
    except (ValueError, OSError) as e:
        raise click.ClickException(str(e)) from None
    click.echo(json.dumps({k: v for k, v in summary.items() if k != "per_task"}))
