"""The bundled GROOT checkpoint's tests: one torch thread (the machine is shared)."""
from __future__ import annotations

import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def bundled_path():
    from evalapp.agents.registry import bundled_groot_checkpoint

    path = bundled_groot_checkpoint()
    assert path.is_file(), f"the bundled checkpoint is missing: {path} (see groot/weights/README.md)"
    return path
