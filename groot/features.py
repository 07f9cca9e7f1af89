"""State embeddings of a frozen backbone, cached beside the episodes they were computed from.

A training step spends most of its time in the CNN backbone and the spatial pool (the paper's ``Backbone(s_t)`` ->
``x_t``): on the small preset, two thirds of a batch-8 step on a CPU (benchmarks/groot_train_step.py). When the
backbone is a trained one that stays frozen -- as the paper's GROOT starts from a pretrained EfficientNet-B0 -- the
embeddings of a frame never change, so they are computed once per frame and read back instead of the pixels.

Each episode folder gets ``x-<key>.npy``: float16 (T, d), the embedding of each of its frames (all of them, null
steps too: the loader picks the kept ones). ``key`` is a digest of the backbone's and pool's tensors (weights and
BatchNorm statistics), so embeddings of two backbones never mix and a model reads only its own. The embeddings are
computed in eval mode (BatchNorm's running statistics), as inference computes them. float16: half the bytes of
float32 for a relative rounding of 5e-4, far below what separates two frames.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np
import torch

from .frames import resize_frames
from .model import Groot

FROZEN = ("backbone.", "pool.")  # the parameter and buffer names of the part that embeds a frame
CHUNK = 256                      # frames embedded at once: the small preset's activations of 256 frames ~ 0.3 GB


def backbone_key(model: Groot) -> str:
    """12 hex digits of SHA-256 over the frame-embedding part's tensors (names, shapes, values)."""
    h = hashlib.sha256()
    for name, t in sorted(model.state_dict().items()):
        if name.startswith(FROZEN):
            h.update(name.encode())
            h.update(str(tuple(t.shape)).encode())
            h.update(t.detach().cpu().contiguous().float().numpy().tobytes())
    return h.hexdigest()[:12]


def features_file(folder: Path, key: str) -> Path:
    return Path(folder) / f"x-{key}.npy"


def freeze_backbone(model: Groot) -> list[str]:
    """Stop gradients into the frame-embedding part and keep it in eval mode; returns the frozen names."""
    names = []
    for name, p in model.named_parameters():
        if name.startswith(FROZEN):
            p.requires_grad_(False)
            names.append(name)
    model.backbone.eval()
    model.pool.eval()
    return names


@torch.no_grad()
def embed_episode(model: Groot, frames: np.ndarray) -> np.ndarray:
    """(T, H, W, 3) uint8 -> float16 (T, d), in chunks of ``CHUNK`` frames, the model in eval mode."""
    was = model.training
    model.eval()
    try:
        frames = resize_frames(np.asarray(frames), model.config.image_size)
        out = [model.embed_frames(torch.from_numpy(np.ascontiguousarray(frames[i:i + CHUNK]))[None])[0]
               for i in range(0, len(frames), CHUNK)]
    finally:
        model.train(was)
    return torch.cat(out).numpy().astype(np.float16)


def cache_features(model: Groot, folders: Sequence[Path], frames_of: Callable[[int], np.ndarray],
                   log: Optional[Callable[[str], None]] = None) -> str:
    """Write ``x-<key>.npy`` into every folder that lacks it (written under a temporary name and moved into place,
    so an interrupted run leaves no half file and the next resumes). ``frames_of(i)``: folder i's frames.
    Returns the key."""
    key = backbone_key(model)
    todo = [i for i, f in enumerate(folders) if not features_file(f, key).is_file()]
    if todo and log:
        log(f"embedding the frames of {len(todo)} of {len(folders)} episodes with backbone {key}")
    for n, i in enumerate(todo, 1):
        final = features_file(folders[i], key)
        tmp = final.with_name(f"{final.stem}.tmp{os.getpid()}.npy")
        np.save(tmp, embed_episode(model, frames_of(i)))
        os.replace(tmp, final)
        if log and (n % 100 == 0 or n == len(todo)):
            log(f"  embedded {n}/{len(todo)} episodes")
    return key
