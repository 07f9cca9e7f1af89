"""How good is a GROOT checkpoint? Held-out BC loss and a small behavioural check in the embedded world.

Used to measure the bundled checkpoint (groot/weights/README.md) against the untrained model and the random
agent. Everything is seeded; the behavioural check uses the rollout's evaluation world seeds
(``agents.seeds.world_seed``), which the training data never uses (``agents.seeds.dataset_seed``)::

    from evalapp.research.weights_eval import behaviour_check, heldout_bc, untrained_model
    heldout_bc(untrained_model(), "/tmp/groot-run/heldout")
    behaviour_check("groot/weights/groot-small-skillforge.pt", ["collect_wood", "build_pillar"], n_seeds=3, steps=300)
"""
from __future__ import annotations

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
    from groot.losses import segment_loss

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
            out = segment_loss(model, {**b, **goals}, gen).out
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
    from ..agents.episodes import Step, run_episodes
    from ..agents.policies import RandomPolicy
    from ..agents.registry import make_spec
    from ..agents.seeds import stable_int
    from ..sim.env import make_env

    envs = [make_env(task, seed=s, render_size=FAST, max_steps=steps) for s in seeds]
    started = [e.reset() for e in envs]
    if kind == "groot":
        agent.reset(reference, bias_video=bias, cond_scale=cond_scale, batch_size=len(seeds),
                    seed=stable_int("weights_eval", task))

        def act(t: int, obs: list, _infos: list) -> list[dict]:
            return agent.act([{"pov": o["pov"]} for o in obs])
    else:
        policy = RandomPolicy(make_spec("random", "random"))

        class _E:  # the bits of EpisodeSpec RandomPolicy reads
            def __init__(self, s: int):
                self.task, self.seed = task, s

        policy.reset(envs, [_E(s) for s in seeds])

        def act(t: int, obs: list, _infos: list) -> list[dict]:
            return policy.act(obs, envs)
    levels = [0] * len(seeds)

    def after(s: Step) -> bool:
        levels[s.i] = max(levels[s.i], int(s.info.get("level", 0) or 0))
        return False

    run_episodes(envs, act, steps, [o for o, _ in started], [i for _, i in started], after)
    return levels


def ship_checkpoint(src: str | Path, dst: str | Path, record: dict, weights_dtype: str = "bfloat16") -> Path:
    """The bundled file from a training checkpoint: weights in bf16, prior kept (so it can be trained further),
    no optimizer; ``train_args`` and ``record`` (how it was made, its measured quality) stored inside."""
    from groot.checkpoint import load_checkpoint, save_checkpoint
    from groot.train import TrainArgs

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

    from ..agents.seeds import world_seed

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
