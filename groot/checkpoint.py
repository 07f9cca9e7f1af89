"""Checkpoints: the one place GROOT's files are written and read, and where older files are made to load.

A checkpoint is a ``torch.save`` dict, read with ``weights_only=True``:
    format "groot-checkpoint", version, action_space (groot.actions.ACTION_SPACE_VERSION), n_buttons, n_camera,
    config (GrootConfig as a dict), weights_dtype, has_prior, model (state dict), step, params; for resuming also
    optimizer, rng and train_args (groot.train.TrainArgs as a dict); anything in ``extra`` (the bundled files keep
    how they were made there).

    save_checkpoint("run.pt", model, step=100, optimizer=opt, train_args=args)
    model, ckpt = load_checkpoint("run.pt")                  # fp32, eval mode
    export("run.pt", "slim.pt")                              # bf16, no optimizer, no prior encoder
    checkpoint_path("bundled:vpt-bc")                        # a shipped file by name

Older files (``_upgrade``, applied by ``read_checkpoint`` to every file it returns):
  * config fields a file may lack (``FIELDS_ADDED``) are read with the value the files without them were built with:
    ``gate_init`` 0 (Flamingo's closed gates), ``posterior_sigma_init`` 1 (the log-sigma head's zero bias),
    ``conditioning`` "video" with ``goal_frames`` 16 (every such file is a GROOT).
  * a file without ``has_prior`` has its prior encoder; one without ``version`` is version 0, which reads as 1.
  * ``temperature``: in files trained when it divided the combined log-probs before sampling (it now divides the
    logits inside the heads), sampling is unchanged: Gumbel-max of (1+l)*ls(x/T) - l*ls(y/T) and of
    ((1+l)*ls(x) - l*ls(y))/T differ by a per-row constant.
"""
from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any, Optional, Union

import torch

from . import actions as A
from .config import BUNDLED_WEIGHTS, GrootConfig
from .errors import GrootError
from .model import Groot

CHECKPOINT_FORMAT = "groot-checkpoint"
CHECKPOINT_VERSION = 1
WEIGHTS_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16, "float16": torch.float16}
# config fields newer than the first files, with the value those files were built with
FIELDS_ADDED = {"gate_init": 0.0, "posterior_sigma_init": 1.0, "conditioning": "video", "goal_frames": 16}

# the trained small-preset checkpoints shipped with the package (how each was made: groot/weights/README.md)
WEIGHTS = Path(__file__).resolve().parent / "weights"
BUNDLED_FILES = {name: WEIGHTS / file for name, file in BUNDLED_WEIGHTS.items()}  # "bundled", "bundled:vpt-bc", ...
BUNDLED = BUNDLED_FILES["bundled"]


class CheckpointError(GrootError):
    """A file that is not a usable GROOT checkpoint (the message names the file and the problem)."""


def checkpoint_path(ckpt: Union[str, Path]) -> Path:
    """A checkpoint path; the names of ``BUNDLED_FILES`` ("bundled", "bundled:vpt-bc", ...) give the shipped ones."""
    return BUNDLED_FILES.get(str(ckpt), Path(ckpt))


def save_checkpoint(path: Union[str, Path], model: Groot, weights_dtype: str = "float32", step: int = 0,
                    optimizer: Optional[torch.optim.Optimizer] = None, train_args: Optional[Any] = None,
                    extra: Optional[dict] = None, include_prior: bool = True) -> Path:
    """Write a self-describing checkpoint atomically (tmp file + rename, so a crash never leaves half a file).

    ``train_args``: the run's settings (a dataclass, ``groot.train.TrainArgs``), kept so that a run can resume.
    ``include_prior=False`` drops the prior encoder (used only by the training loss): an inference checkpoint.
    """
    if weights_dtype not in WEIGHTS_DTYPES:
        raise ValueError(f"weights_dtype {weights_dtype!r}: choose from {', '.join(WEIGHTS_DTYPES)}")
    state = {k: (v.to(WEIGHTS_DTYPES[weights_dtype]) if v.is_floating_point() else v)
             for k, v in model.state_dict().items() if include_prior or not k.startswith("prior.")}
    ckpt = {
        "format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "action_space": A.ACTION_SPACE_VERSION,
        "n_buttons": A.N_BUTTONS, "n_camera": A.N_CAMERA, "config": model.config.to_dict(),
        "weights_dtype": weights_dtype, "has_prior": include_prior and model.prior is not None, "model": state,
        "step": step, "params": model.num_params(),
    }
    if optimizer is not None:
        ckpt["optimizer"] = optimizer.state_dict()
        ckpt["rng"] = torch.get_rng_state()
    if train_args is not None:
        ckpt["train_args"] = dataclasses.asdict(train_args)
    if extra:
        ckpt.update(extra)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(ckpt, tmp)
    os.replace(tmp, path)
    return path


def _upgrade(ckpt: dict) -> dict:
    """An older file's dict in today's layout (the module docstring lists what older files lack)."""
    return {**ckpt, "config": {**FIELDS_ADDED, **ckpt["config"]}, "has_prior": ckpt.get("has_prior", True)}


def read_checkpoint(path: Union[str, Path], map_location: Union[str, torch.device] = "cpu") -> dict:
    """The checkpoint dict of ``path``, in today's layout; a ``CheckpointError`` for anything else."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        ckpt = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # torch raises many types for a corrupt / foreign file
        raise CheckpointError(f"{path}: not a readable torch checkpoint ({type(exc).__name__}: {exc})") from exc
    if not isinstance(ckpt, dict) or ckpt.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a GROOT checkpoint (no format={CHECKPOINT_FORMAT!r})")
    if ckpt.get("action_space") != A.ACTION_SPACE_VERSION:
        raise CheckpointError(f"{path}: action space {ckpt.get('action_space')!r}, this code speaks "
                              f"{A.ACTION_SPACE_VERSION!r}")
    if ckpt.get("version", 0) > CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {ckpt['version']} is newer than this code "
                              f"({CHECKPOINT_VERSION})")
    return _upgrade(ckpt)


def load_checkpoint(path: Union[str, Path],
                    map_location: Union[str, torch.device] = "cpu") -> tuple[Groot, dict]:
    """-> (model in fp32, eval mode, on map_location; the checkpoint dict)."""
    ckpt = read_checkpoint(path, map_location)
    model = Groot(GrootConfig.from_dict(ckpt["config"]))
    state = {k: v.float() if v.is_floating_point() else v for k, v in ckpt["model"].items()}
    missing, unexpected = model.load_state_dict(state, strict=False)
    missing = [k for k in missing if not (k.startswith("prior.") and not ckpt["has_prior"])]
    if missing or unexpected:
        raise CheckpointError(f"{path}: weights do not match the config (missing {missing[:3]}, "
                              f"unexpected {unexpected[:3]})")
    return model.to(map_location).eval(), ckpt


def export(src: Union[str, Path], dst: Union[str, Path], weights_dtype: str = "bfloat16",
           include_prior: bool = False) -> Path:
    """Slim inference checkpoint: weights in ``weights_dtype``, no optimizer, no prior encoder by default."""
    model, ckpt = load_checkpoint(src)
    return save_checkpoint(dst, model, weights_dtype, int(ckpt.get("step", 0)), include_prior=include_prior,
                           extra={"exported_from": Path(src).name})
