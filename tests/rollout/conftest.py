"""Fixtures for the rollout tests: real instance folders (SQLite file + video store), an untrained GROOT checkpoint
(small preset) saved once per session. The helpers (the CLI run in-process, rollout rows, ...) are in
tests/helpers/rollout.py."""
from __future__ import annotations

import os

import pytest

os.environ.setdefault("NUMBA_NUM_THREADS", "2")


@pytest.fixture
def inst(tmp_path):
    """An initialised instance folder: (folder, Database)."""
    from evalapp.store.db import Database
    from evalapp.store.setup import init_db

    folder = tmp_path / "instance"
    (folder / "videos").mkdir(parents=True)
    db = Database(f"sqlite:///{folder / 'evalapp.db'}")
    init_db(db)
    yield folder, db
    db.dispose()


@pytest.fixture(scope="session")
def groot_checkpoint(tmp_path_factory):
    import torch

    from groot.config import get_preset
    from groot.model import Groot
    from groot.train import save_checkpoint

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("groot") / "groot_small_untrained.pt"
    save_checkpoint(path, Groot(get_preset("small")), include_prior=False)
    return path
