"""Fixtures for the rollout tests: real instance folders (SQLite file + video store; the ``app`` of
tests/conftest.py is on an initialised one too), an untrained GROOT checkpoint (small preset) saved once per
session. The helpers (the CLI run in-process, rollout rows, ...) are in tests/helpers/rollout.py."""
from __future__ import annotations

import os

import pytest

os.environ.setdefault("NUMBA_NUM_THREADS", "2")


@pytest.fixture
def inst(make_instance):
    """The initialised instance (tests/conftest.py, ``make_instance``) as (folder, Database): the CLI under test
    opens the folder itself."""
    made = make_instance()
    return made.folder, made.db


@pytest.fixture(scope="session")
def groot_checkpoint(tmp_path_factory):
    import torch

    from groot.checkpoint import save_checkpoint
    from groot.config import get_preset
    from groot.model import Groot

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("groot") / "groot_small_untrained.pt"
    save_checkpoint(path, Groot(get_preset("small")), include_prior=False)
    return path
