"""The evaluation's figures (``evaluate.evaluate``'s result -> PNG files): the goal-following heatmaps, the
condition-scale curve, the goal space. Figures with their own Agg canvas, as ``evalapp.plots`` draws them."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .. import plots  # noqa: F401 - sets the Agg backend and plain-text labels before any figure is made
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402


def _save(fig: Figure, path: Path) -> str:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=plots.DPI, bbox_inches="tight")
    return path.name


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def matrix_png(name: str, m: dict, top: dict, path: Path) -> str:
    """Heatmap of mean levels; colour = the level as a share of the column task's top rung, so tasks with short
    and long rubrics read alike; a box marks each column's strictly largest cell (none where it ties)."""
    cells = np.asarray(m["cells"], dtype=float)
    tops = np.array([max(1, top.get(t, 1)) for t in m["cols"]], dtype=float)
    n = len(m["rows"])
    fig = Figure(figsize=(1.0 * n + 3.2, 0.8 * n + 2.2))
    ax = fig.subplots()
    im = ax.imshow(cells / tops[None, :], vmin=0, vmax=1, cmap="viridis")
    for r in range(n):
        for c in range(n):
            ax.text(c, r, f"{cells[r, c]:.2f}", ha="center", va="center", fontsize=8,
                    color="white" if cells[r, c] / tops[c] < 0.6 else "black")
    for c in range(n):  # a box on a column's strictly largest cell: red on the diagonal, orange elsewhere
        top_rows = np.flatnonzero(cells[:, c] == cells[:, c].max())
        if len(top_rows) == 1:
            r = int(top_rows[0])
            ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, lw=2,
                                   edgecolor="red" if r == c else "orange"))
    ax.set_xticks(range(n), m["cols"], rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(n), m["rows"], fontsize=8)
    ax.set_xlabel("task scored (rubric)")
    ax.set_ylabel("task of the reference video given")
    fig.colorbar(im, ax=ax, label="mean level / top level of the column's task")
    ax.set_title(f"{name}: goal following ({sum(m['diagonal_best'])} of {n} diagonals strictly best)")
    return _save(fig, path)


def sweep_png(sweep: dict, baseline: float | None, path: Path) -> str:
    """Mean level against lambda (GROOT); a dashed line at VPT(bc)'s mean level on the same tasks and worlds."""
    lams = sorted(sweep, key=float)
    x = [float(k) for k in lams]
    fig = Figure(figsize=(8.5, 4.2), layout="constrained")
    ax = fig.subplots()
    tasks = sorted(sweep[lams[0]]["per_task"])
    for i, t in enumerate(tasks):  # one colour per task, named in the legend beside the axes
        ax.plot(x, [sweep[k]["per_task"][t] for k in lams], "-", lw=0.9, alpha=0.6, color=f"C{i % 10}", label=t)
    ax.plot(x, [sweep[k]["mean"] for k in lams], "o-", lw=2.2, color="black", label="mean over tasks")
    if baseline is not None:
        ax.axhline(baseline, ls="--", color="#c44e52", label="VPT(bc), mean")
    ax.set_xlabel("condition scale λ")
    ax.set_ylabel("mean rubric level (task asked for)")
    ax.set_title("GROOT: condition-scale sweep")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return _save(fig, path)


def goal_space_png(spaces: dict, path: Path) -> str:
    """One PCA scatter per conditioned agent, coloured by the reference's task."""
    names = sorted(spaces)
    fig = Figure(figsize=(5.5 * len(names) + 2.5, 5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(names)))
    tasks = sorted({t for g in spaces.values() for t in g["labels"]})
    colours = {t: f"C{i % 10}" for i, t in enumerate(tasks)}
    for ax, name in zip(axes, names):
        g = spaces[name]
        xy = np.asarray(g["xy"], dtype=float).reshape(-1, 2)
        for t in tasks:
            sel = [i for i, lab in enumerate(g["labels"]) if lab == t]
            ax.scatter(xy[sel, 0], xy[sel, 1], s=18, color=colours[t], label=t)
        ax.set_title(f"{name}: NC accuracy {g['nc_accuracy']:.2f} (chance {g['chance']:.2f})", fontsize=10)
        ax.set_xlabel(f"PC1 ({100 * g['explained'][0]:.0f} %)")
        ax.set_ylabel(f"PC2 ({100 * g['explained'][1]:.0f} %)" if len(g["explained"]) > 1 else "PC2")
    axes[-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.suptitle("Goal embeddings of the reference videos (PCA)")
    return _save(fig, path)


def write_figures(result: dict, out: Path) -> list[str]:
    """Every figure the result has data for, written into ``out``; returns the file names."""
    from ..sim.tasks import TASKS

    files = []
    top = {t: int(TASKS[t].max_level) for t in result["settings"]["tasks"]}
    for name, gm in result.get("goal_following", {}).items():
        if "groups" in gm:
            for group, m in gm["groups"].items():
                files.append(matrix_png(f"{name}, {group}", m, top, out / f"matrix_{_slug(name)}_{group}.png"))
        else:
            files.append(matrix_png(name, gm, top, out / f"matrix_{_slug(name)}.png"))
    if "lambda_sweep" in result:
        vpt = result.get("goal_following", {}).get("VPT(bc)")
        mats = [] if vpt is None else list(vpt["groups"].values()) if "groups" in vpt else [vpt]
        base = None if not mats else float(np.mean([v for m in mats for v in np.diag(np.asarray(m["cells"], float))]))
        files.append(sweep_png(result["lambda_sweep"], base, out / "lambda_sweep.png"))
    if result.get("goal_space"):
        files.append(goal_space_png(result["goal_space"], out / "goal_space.png"))
    return files

