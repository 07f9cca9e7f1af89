"""Fixtures for the CLI tests: `evalapp init` is under test here, so the app starts on a bare instance."""
from __future__ import annotations

import pytest


@pytest.fixture
def app(make_instance):
    """The Flask app on an instance folder whose database does not exist yet (overrides tests/conftest.py's)."""
    return make_instance(web=True, initialised=False).app
