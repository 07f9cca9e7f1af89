"""``evalapp ratings FILE`` and ``evalapp simulate``: thin click wrappers over the plain functions of
:mod:`evalapp.ratings`.

The ``evalapp`` group loads both when they are asked for (``LAZY_COMMANDS``). Errors are
``click.ClickException`` naming the file (and line), never a traceback. NumPy and the rating code are imported by
the commands' bodies, so that ``--help`` answers at once (the choices come from ``defaults``).
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable

from typing import TYPE_CHECKING

import click

from .params import DecimalNumber, WholeNumber
from ..ratings.defaults import ELO_ORDERS, SCHEDULER_NAMES, TIES_MODELS
from ..ratings.formats import FORMATS
from ..ratings.minimums import PROVISIONAL_JUDGMENTS, PROVISIONAL_WIDTH

if TYPE_CHECKING:
    import numpy as np

    from ..ratings.io import Judgments

__all__ = ["ratings_cmd", "simulate_cmd", "parse_anchor", "skillforge_groups"]


def parse_anchor(text: str) -> tuple[str, float]:
    """"NAME=1500" -> (NAME, 1500.0); "NAME" -> (NAME, 1500.0). Splits at the LAST "=" (names may hold "=")."""
    if "=" in text:
        name, _, value = text.rpartition("=")
        try:
            v = float(value)
        except ValueError:
            raise click.BadParameter(f"{text!r}: the rating after '=' must be a number, e.g. VPT(bc)=1500") from None
        if not math.isfinite(v):
            raise click.BadParameter(f"{text!r}: the anchor rating must be finite")
        if not name:
            raise click.BadParameter(f"{text!r}: no agent name before '='")
        return name, v
    return text, 1500.0


def file_covariates(j: Judgments) -> dict[str, np.ndarray]:
    """Style-control covariates from a judgments file's optional columns (left, frames_a, frames_b)."""
    from ..ratings.style import style_covariates

    return style_covariates(len(j), left=j.left, frames_a=j.frames_a, frames_b=j.frames_b)


def skillforge_groups() -> dict[str, str]:
    """{task id: group} of the bundled SkillForge registry (``evalapp.tasks``)."""
    from ..tasks import load_tasks

    return {tid: t.group for tid, t in load_tasks().items()}


def rate_file(path: str | os.PathLike[str], anchor: str, anchor_value: float, bootstrap: int, seed: int,
              tasks: Iterable[str] = (), exclude_annotators: Iterable[str] = (), elo_orders: int = ELO_ORDERS,
              ties: str = "half", style_control: bool = False) -> dict:
    """Read, filter, rate: returns the leaderboard dict extended with "source" (file, rows used, bad rows)."""
    import numpy as np

    from ..ratings.io import JudgmentFileError, judgment_mask, read_judgments
    from ..ratings.leaderboard import build_leaderboard, style_note

    try:
        j = read_judgments(path)
    except JudgmentFileError as e:
        raise click.ClickException(str(e)) from None
    if tasks or exclude_annotators:
        j = j.subset(judgment_mask(len(j), task=j.task, tasks=set(tasks) if tasks else None,
                                   annotator=j.annotator, exclude_annotators=set(exclude_annotators)))
    if len(j) == 0:
        detail = "; ".join(f"line {b.line}: {b.reason}" for b in j.bad[:5])
        more = f" (and {len(j.bad) - 5} more)" if len(j.bad) > 5 else ""
        raise click.ClickException(f"{path}: no valid judgments to rate" + (f" - {detail}{more}" if detail else ""))
    groups = None
    reg = skillforge_groups()
    if all(t is not None for t in j.task):
        # SkillForge task ids group by the registry's task group; other task names are their own group
        groups = [reg.get(t, t) for t in j.task]
    board = build_leaderboard(j.agents, j.a, j.b, j.score, anchor=anchor, groups=groups, bootstrap=bootstrap,
                              rng=np.random.default_rng(seed), anchor_value=anchor_value, left=j.left,
                              elo_orders=elo_orders, ties=ties, style=file_covariates(j) if style_control else None)
    if style_control:
        missing = board["style"]["not_fitted"]
        if j.left is None:
            missing["left"] = "the file does not say in every row which agent was shown on the left"
        if j.frames_a is None:
            missing["length"] = missing["ended_early"] = "the file has no frames_a and frames_b"
        missing["difficulty"] = ("a judgments file gives one seed for both videos and no programmatic levels: a "
                                 "seed's difficulty is not known")
        board["notes"]["style"] = style_note(board["style"])
    board["source"] = {"file": str(path), "judgments": len(j), "seed": seed,
                       "bad_rows": [{"line": b.line, "reason": b.reason} for b in j.bad]}
    return board


@click.command("ratings")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--anchor", default="VPT(bc)=1500", show_default=True, metavar="NAME[=RATING]",
              help="Agent whose Elo and BT are shifted to RATING (default 1500).")
@click.option("--bootstrap", default=1000, show_default=True, type=WholeNumber(0, 100_000),
              help="Bootstrap rounds for the BT intervals (0: none).")
@click.option("--elo-orders", default=ELO_ORDERS, show_default=True, type=WholeNumber(0, 100_000),
              help="Random orders of the judgments for the Elo over orders (median and 95% range; 0: none).")
@click.option("--seed", default=0, show_default=True, type=WholeNumber(), help="Seed of the bootstrap and the orders.")
@click.option("--ties", default="half", show_default=True, type=click.Choice(TIES_MODELS),
              help="How BT counts a tie: half a win, or the Davidson model (a tie parameter nu, reported).")
@click.option("--style-control", is_flag=True,
              help="Also fit BT with covariates (side, length difference, ended early) from the optional columns "
                   "left, frames_a, frames_b: controlled ratings and each covariate's coefficient.")
@click.option("--format", "fmt", default="table", show_default=True, type=click.Choice(FORMATS))
@click.option("--task", "tasks", multiple=True, help="Only judgments of this task (repeatable).")
@click.option("--exclude-annotator", "exclude", multiple=True, help="Drop this annotator's judgments (repeatable).")
def ratings_cmd(file: str, anchor: str, bootstrap: int, elo_orders: int, seed: int, ties: str, style_control: bool,
                fmt: str, tasks: tuple[str, ...], exclude: tuple[str, ...]) -> None:
    """Leaderboard (Elo, Elo over random orders, TrueSkill, Bradley-Terry with anchored intervals) from a
    judgments FILE (CSV or JSONL).

    Columns: agent_a, agent_b, outcome (a|b|tie); optional task, annotator, left (agent on the left), time,
    frames_a, frames_b (video lengths, for --style-control), seed.
    Bad rows are reported by line number and skipped.

    Example: evalapp ratings judgments.csv --anchor "VPT(bc)=1500" --format markdown
    """
    from ..ratings.leaderboard import format_leaderboard

    name, value = parse_anchor(anchor)
    board = rate_file(file, name, value, bootstrap, seed, tasks, exclude, elo_orders, ties, style_control)
    for b in board["source"]["bad_rows"] if fmt != "json" else []:
        click.echo(f"{file}: line {b['line']}: {b['reason']} (skipped)", err=True)
    click.echo(format_leaderboard(board, fmt), nl=False)


def _crowd_simulation(strengths: np.ndarray, annotators: int, judgments: int, random_share: float, alpha: float,
                      studies: int, seed: int, as_json: bool) -> None:
    """``evalapp simulate --annotators N``: random voters, the outlier check, tau with and without the flagged."""
    from ..ratings.crowd_sim import CrowdSimConfig, simulate_crowd_studies

    per = judgments // annotators
    if per < 1:
        raise click.BadParameter(f"--judgments {judgments} over {annotators} annotators is less than one each")
    out = simulate_crowd_studies(CrowdSimConfig(strengths, annotators, per, random_share, alpha), studies, seed)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"{studies} crowd stud{'y' if studies == 1 else 'ies'}: {len(strengths)} agents, {annotators} "
               f"annotators x {per} judgments, {random_share:.0%} voting at random; outlier test alpha {alpha:g}")
    click.echo(f"random voters flagged: {out['random_flagged']} of {out['random']} "
               f"({out['random_flagged_share'] if out['random'] else 0:.1%}); honest annotators flagged: "
               f"{out['honest_flagged']} of {out['honest']} ({out['false_flag_share'] or 0:.1%})")
    click.echo(f"Kendall tau (mean): clean study {out['tau_clean']:.3f}, as judged {out['tau_judged']:.3f}, "
               f"flagged excluded {out['tau_excluded']:.3f}")


def _compare(names: str, strengths: np.ndarray, studies: int, n: int, seed: int, workers: int, common: dict,
             as_json: bool) -> None:
    """``evalapp simulate --compare a,b,c``: the same studies under each scheduler, judgments needed side by side."""
    scheds = [x.strip() for x in names.split(",") if x.strip()]
    from ..ratings.simulate import compare_schedulers

    unknown = [x for x in scheds if x not in SCHEDULER_NAMES]
    if len(scheds) < 2 or unknown:
        why = f"unknown scheduler {unknown[0]!r}" if unknown else "name at least two schedulers"
        raise click.BadParameter(f"{why}; choose from {', '.join(SCHEDULER_NAMES)}", param_hint="--compare")
    out = compare_schedulers(strengths, studies, n, seed, schedulers=scheds, workers=workers, **common)
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"{studies} stud{'y' if studies == 1 else 'ies'} per scheduler, {len(strengths)} agents, horizon {n}; "
               f"judgments needed to reach and hold tau >= 0.9 (failures count as above the horizon)")
    click.echo(f"{'scheduler':<10} {'median':>7} {'p90':>7} {'held':>6} {'ratio median':>13} {'ratio p90':>10}")

    def fmt(x: float | None, spec: str) -> str:
        return "-" if x is None else format(x, spec)

    for name in scheds:
        r = out["schedulers"][name]
        base = name == scheds[0]
        click.echo(f"{name:<10} {fmt(r['needed_median'], '.0f'):>7} {fmt(r['needed_p90'], '.0f'):>7} "
                   f"{r['reached_and_held']:>6} {'1' if base else fmt(r.get('ratio_median'), '.2f'):>13} "
                   f"{'1' if base else fmt(r.get('ratio_p90'), '.2f'):>10}")


@click.command("simulate")
@click.option("--agents", "k", default=7, show_default=True, type=WholeNumber(2, 200))
@click.option("--tasks", "t", default=30, show_default=True, type=WholeNumber(1, 10_000))
@click.option("--judgments", "n", default=3000, show_default=True, type=WholeNumber(1, 10_000_000),
              help="Judgments per study (the horizon).")
@click.option("--scheduler", default="active", show_default=True, type=click.Choice(SCHEDULER_NAMES))
@click.option("--annotator-noise", default=0.0, show_default=True, type=DecimalNumber(0, 1),
              help="Chance of a random answer.")
@click.option("--position-bias", default=0.0, show_default=True, type=DecimalNumber(0, 1),
              help="Extra chance of answering 'left'.")
@click.option("--seed", default=0, show_default=True, type=WholeNumber())
@click.option("--studies", default=1, show_default=True, type=WholeNumber(1, 100_000))
@click.option("--top", default=1800.0, show_default=True, type=DecimalNumber(0, 10_000), help="True Elo of the strongest agent.")
@click.option("--bottom", default=1420.0, show_default=True, type=DecimalNumber(0, 10_000), help="True Elo of the weakest agent.")
@click.option("--batch", default=10, show_default=True, type=WholeNumber(1, 10_000),
              help="Queue size: judgments between BT refits and tau checkpoints.")
@click.option("--bootstrap", default=1000, show_default=True, type=WholeNumber(0, 100_000),
              help="Bootstrap rounds for the final intervals (interval coverage).")
@click.option("--anchor", "anchor", default=None, type=WholeNumber(1, 200),
              help="Agent (1 = strongest) pinned at 1500 in the coverage check [default: the middle one].")
@click.option("--workers", default=1, show_default=True, type=WholeNumber(1, 256),
              help="Processes to run the studies in (each study has its own seed: the figures do not change).")
@click.option("--annotators", default=None, type=WholeNumber(2, 100_000),
              help="A crowd study instead: this many annotators share the judgments; with --random-annotators.")
@click.option("--random-annotators", default=0.2, show_default=True, type=DecimalNumber(0, 1),
              help="With --annotators: the share of annotators who answer at random (the outlier check's prey).")
@click.option("--outlier-alpha", default=0.01, show_default=True, type=DecimalNumber(0, 0.5, lo_open=True),
              help="With --annotators: the outlier test's false-positive rate.")
@click.option("--compare", default=None, metavar="S1,S2,...",
              help="Run these schedulers on the same simulated studies (same seeds) and compare the judgments each "
                   "needs with the first's, e.g. uniform,balanced,active.")
@click.option("--provisional-judgments", default=PROVISIONAL_JUDGMENTS, show_default=True, type=WholeNumber(0),
              help="Stability rule checked on the final intervals: provisional below this many judgments...")
@click.option("--provisional-width", "provisional_widths", default=(PROVISIONAL_WIDTH,), show_default=True,
              multiple=True, type=DecimalNumber(0, 100_000), help="(repeatable: a line for each) ...or with a 95% BT interval at least this wide (Elo).")
@click.option("--json", "as_json", is_flag=True, help="Print the full summary as JSON.")
def simulate_cmd(k: int, t: int, n: int, scheduler: str, annotator_noise: float, position_bias: float, seed: int,
                 studies: int, top: float, bottom: float, batch: int, bootstrap: int, anchor: int | None,
                 workers: int, annotators: int | None, random_annotators: float, outlier_alpha: float,
                 compare: str | None, provisional_judgments: int, provisional_widths: tuple[float, ...],
                 as_json: bool) -> None:
    """Simulated studies with known Bradley-Terry strengths through the real scheduler and rating code.

    Reports Kendall tau to the truth, the coverage of the anchored 95% intervals (every bootstrap round anchored)
    of the anchored truth, and the judgments needed to reach and then hold tau >= 0.9.
    Example: evalapp simulate --agents 7 --judgments 2000 --scheduler active --studies 20
    """
    from ..ratings.simulate import SimConfig, simulate_studies, strengths_between

    if annotators is not None:
        _crowd_simulation(strengths_between(top, bottom, k), annotators, n, random_annotators, outlier_alpha, studies,
                          seed, as_json)
        return
    if annotator_noise + position_bias > 1.0:
        raise click.BadParameter("annotator noise + position bias must not exceed 1")
    if anchor is not None and anchor > k:
        raise click.BadParameter(f"--anchor {anchor}: there are only {k} agents (1 = strongest)")
    common = dict(n_tasks=t, n_groups=min(6, t), annotator_noise=annotator_noise, position_bias=position_bias,
                  batch=batch, bootstrap=bootstrap, anchor=None if anchor is None else anchor - 1,
                  provisional_judgments=provisional_judgments, provisional_width=provisional_widths[0])
    if compare is not None:
        _compare(compare, strengths_between(top, bottom, k), studies, n, seed, workers, common, as_json)
        return
    cfg = SimConfig(strengths=strengths_between(top, bottom, k), judgments=n, scheduler=scheduler, **common)
    out = simulate_studies(cfg, studies, seed, workers, extra_widths=provisional_widths[1:])
    if as_json:
        click.echo(json.dumps(out, indent=2))
        return
    med = out["needed_median"]
    p90 = out["needed_p90"]
    click.echo(f"{studies} stud{'y' if studies == 1 else 'ies'} of {k} agents ({top:g}..{bottom:g}), {n} judgments, "
               f"scheduler {scheduler}, noise {annotator_noise:g}, position bias {position_bias:g}")
    click.echo(f"final Kendall tau (mean): {out['final_tau_mean']:.3f}")
    if out["coverage"] is not None:
        strength = cfg.strengths[out["anchor"]]
        click.echo(f"95% BT interval coverage of the anchored truth ({k - 1} non-anchor agents; agent "
                   f"{out['anchor'] + 1} of true strength {strength:.1f} pinned at {cfg.anchor_value:g} in every "
                   f"bootstrap round): {out['coverage']:.1%}")
    click.echo(f"reached and held tau >= 0.9: {out['reached_and_held']} of {studies}; judgments needed: median "
               f"{'-' if med is None else int(med)}, 90th percentile {'-' if p90 is None else int(p90)}")
    click.echo(f"share of 'left' answers: {out['left_share_mean']:.3f}")
    for st in [out["stability"], *out.get("stability_more", [])] if out.get("stability") else []:
        cov = "-" if st["stable_coverage"] is None else f"{st['stable_coverage']:.1%}"
        err = "-" if st["stable_error_p95"] is None else f"{st['stable_error_p95']:.1f}"
        click.echo(f"stability rule (provisional below {st['judgments']} judgments or with an interval >= "
                   f"{st['width']:g} Elo): {st['provisional_share']:.1%} of non-anchor agents provisional; the "
                   f"{st['stable_agents']} stable: coverage {cov}, 95th percentile |error| {err} Elo")
