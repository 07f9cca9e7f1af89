"""How good is a GROOT checkpoint? Held-out BC loss and a small behavioural check in the embedded world.

Used to measure the bundled checkpoint (groot/weights/README.md) against the untrained model and the random
agent. Everything is seeded; the behavioural check uses the rollout's evaluation world seeds
(``runner.world_seed``), which the training data never uses (``dataset.dataset_seed``).

    .venv/bin/python -m evalapp.research.weights_eval --heldout /tmp/groot-run/heldout \\
        --tasks collect_wood,collect_dirt,build_pillar,hunt_animals --seeds 3 --steps 300
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Optional, Sequence

import numpy as np

if TYPE_CHECKING:
    from groot.agent import GrootAgent
    from groot.model import Groot

FAST = (128, 128)  # the small preset's input = the env's fast path (the agent's squashed view)


def untrained_model(seed: int = 0) -> Groot:
    """The small preset as ``groot.train.train`` initialises it with this seed (its step-0 weights)."""
    import torch

    from groot.config import get_preset
    from groot.model import Groot

    torch.manual_seed(seed)
    return Groot(get_preset("small")).eval()


def heldout_bc(model: Groot, data_dir: str | Path, batch: int = 4, seed: int = 0) -> dict:
    """Mean BC loss (NLL of the expert's actions, paper eq. 3's first term; goal = mu of q on the segment
    itself, as in training) and KL over every segment of the episodes in ``data_dir``. The twins: VPT(bc) has no
    goal (KL 0); STEVE-1(visual)'s goal is a hindsight one drawn as in training, from a seeded generator."""
    import torch

    from groot.data import EpisodeDataset

    ds = EpisodeDataset(data_dir, model.config.image_size, model.config.chunk)
    gen = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    tot = {"bc": 0.0, "bc_button": 0.0, "bc_camera": 0.0, "kl": 0.0}
    n = 0
    model.eval()
    with torch.no_grad():
        for i in range(0, len(ds), batch):
            idx = list(range(i, min(i + batch, len(ds))))
            b = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in ds.batch(idx).items()}
            goals = {}
            if model.config.conditioning == "last_frames":
                goals = {k: torch.from_numpy(v) for k, v in ds.goal_batch(idx, rng, model.config.goal_frames).items()}
            out, _ = model(b["frames"], b["prev_button"], b["prev_camera"], b["first"], b["button"], b["camera"],
                           b["mask"], generator=gen, **goals)
            for k in tot:
                tot[k] += float(out.get(k, 0.0)) * len(idx)
            n += len(idx)
    return {**{k: round(v / n, 4) for k, v in tot.items()}, "segments": n, "episodes": len(ds.episodes)}


def _references(tasks: Sequence[str], cache: Optional[str] = None):
    """Reference videos (the rollout's: the expert in another biome/seed) and the free-travel bias video, made on
    the fast path (identical to resizing the 640x360 ones); cached in an .npz when ``cache`` is given."""
    from ..agents.references import make_bias, make_task_reference

    if cache and Path(cache).is_file():
        z = np.load(cache)
        if all(t in z for t in tasks):
            return {t: z[t] for t in tasks}, z["bias"]
    refs = {t: make_task_reference(t, size=FAST)[0] for t in tasks}
    bias = make_bias(size=FAST)[0]
    if cache:
        np.savez(cache, bias=bias, **refs)
    return refs, bias


def run_agent(kind: str, task: str, seeds: Sequence[int], steps: int, agent: Optional[GrootAgent] = None,
              reference: Optional[np.ndarray] = None, bias: Optional[np.ndarray] = None,
              cond_scale: float = 1.5) -> list[int]:
    """Best rubric level reached in each world seed. kind: 'groot' (``agent`` = GrootAgent) or 'random'."""
    from ..sim.env import make_env
    from ..agents.registry import make_spec
    from ..agents.policies import RandomPolicy, stable_int

    envs = [make_env(task, seed=s, render_size=FAST, max_steps=steps) for s in seeds]
    obs = [e.reset()[0] for e in envs]
    if kind == "groot":
        agent.reset(reference, bias_video=bias, cond_scale=cond_scale, batch_size=len(seeds),
                    seed=stable_int("weights_eval", task))
    else:
        policy = RandomPolicy(make_spec("random", "random"))

        class _E:  # the bits of EpisodeSpec RandomPolicy reads
            def __init__(self, s: int):
                self.task, self.seed = task, s

        policy.reset(envs, [_E(s) for s in seeds])
    levels = [0] * len(seeds)
    for _ in range(steps):
        acts = agent.act([{"pov": o["pov"]} for o in obs]) if kind == "groot" else policy.act(obs, envs)
        for i, (env, a) in enumerate(zip(envs, acts)):
            obs[i], _r, _te, _tr, info = env.step(a)
            levels[i] = max(levels[i], int(info.get("level", 0) or 0))
    return levels


def ship_checkpoint(src: str | Path, dst: str | Path, record: dict, weights_dtype: str = "bfloat16") -> Path:
    """The bundled file from a training checkpoint: weights in bf16, prior kept (so it can be trained further),
    no optimizer; ``train_args`` and ``record`` (how it was made, its measured quality) stored inside."""
    from groot.train import TrainArgs, load_checkpoint, save_checkpoint

    model, ckpt = load_checkpoint(src)
    args = TrainArgs(**ckpt["train_args"]) if "train_args" in ckpt else None
    return save_checkpoint(dst, model, weights_dtype, int(ckpt.get("step", 0)), train_args=args,
                           extra={"exported_from": Path(src).name, "skillforge": record})


AGENTS = ("groot_trained", "groot_untrained", "random")


def behaviour_check(checkpoint: str | Path, tasks: Sequence[str], n_seeds: int = 3, steps: int = 300,
                    cond_scale: float = 1.5, base_seed: int = 0, agents: Sequence[str] = AGENTS,
                    ref_cache: Optional[str] = None,
                    log: Callable[[str], None] = print) -> dict:
    """Mean programmatic rubric level per task for: the checkpoint, the untrained model, the random agent."""
    from groot.agent import GrootAgent

    from ..rollout.runner import world_seed

    refs, bias = _references(tasks, ref_cache)
    models = {}
    if "groot_trained" in agents:
        models["groot_trained"] = GrootAgent.load(checkpoint)
    if "groot_untrained" in agents:
        models["groot_untrained"] = GrootAgent(untrained_model())
    result: dict = {}
    for task in tasks:
        seeds = [world_seed(base_seed, task, k) for k in range(n_seeds)]
        row = {}
        for name, agent in models.items():
            t0 = time.perf_counter()
            lv = run_agent("groot", task, seeds, steps, agent, refs[task], bias, cond_scale)
            row[name] = {"levels": lv, "mean": round(float(np.mean(lv)), 3), "s": round(time.perf_counter() - t0, 1)}
            log(f"{task} {name} {lv} ({row[name]['s']} s)")
        if "random" in agents:
            lv = run_agent("random", task, seeds, steps)
            row["random"] = {"levels": lv, "mean": round(float(np.mean(lv)), 3)}
            log(f"{task} random {lv}")
        result[task] = row
    return result


def main(argv: Optional[Sequence[str]] = None) -> None:
    import torch

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", default=None, help="default: the bundled groot/weights checkpoint")
    p.add_argument("--heldout", default=None, help="episode folder for the held-out BC loss")
    p.add_argument("--tasks", default="collect_wood,collect_dirt,build_pillar,hunt_animals")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--cond-scale", type=float, default=1.5)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--skip-behaviour", action="store_true")
    p.add_argument("--agents", default=",".join(AGENTS), help=f"subset of {','.join(AGENTS)}")
    p.add_argument("--ref-cache", default=None, help=".npz cache of the reference videos")
    p.add_argument("--out", default=None, help="write the JSON result here too")
    a = p.parse_args(argv)
    torch.set_num_threads(a.threads)
    from groot.train import load_checkpoint

    from ..agents.registry import bundled_groot_checkpoint

    ckpt = a.checkpoint or str(bundled_groot_checkpoint())
    res: dict = {"checkpoint": ckpt}
    if a.heldout:
        res["heldout_bc_untrained"] = heldout_bc(untrained_model(), a.heldout)
        print(json.dumps({"untrained": res["heldout_bc_untrained"]}), flush=True)
        res["heldout_bc_trained"] = heldout_bc(load_checkpoint(ckpt)[0], a.heldout)
        print(json.dumps({"trained": res["heldout_bc_trained"]}), flush=True)
    if not a.skip_behaviour:
        res["behaviour"] = behaviour_check(ckpt, a.tasks.split(","), a.seeds, a.steps, a.cond_scale,
                                           agents=a.agents.split(","), ref_cache=a.ref_cache,
                                           log=lambda m: print(m, flush=True))
        res["behaviour_settings"] = {"seeds": a.seeds, "steps": a.steps, "cond_scale": a.cond_scale}
    text = json.dumps(res, indent=2)
    print(text)
    if a.out:
        Path(a.out).write_text(text)


if __name__ == "__main__":
    main()
