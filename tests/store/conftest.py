"""Fixtures for the store's tests: the initialised instance (tests/conftest.py, ``make_instance``) without the web
app: its Database on a real SQLite file and its video store."""
from __future__ import annotations

import pytest


@pytest.fixture
def db(make_instance):
    return make_instance().db


@pytest.fixture
def video_dir(make_instance):
    return make_instance().video_dir
