"""Fixtures for the play tests."""
from __future__ import annotations

import pytest

from tests.helpers.arena import bearer
from tests.helpers.play import STEPS


@pytest.fixture
def play(make_instance):
    """``play(steps=STEPS, **settings)``: an instance whose /play episodes last ``steps``, its client, and the
    Bearer headers of an admin and of an annotator (alice)."""
    made = []

    def make(steps: int = STEPS, **settings):
        from evalapp.store.annotators import create_annotator

        inst = make_instance(web=True, PLAY_SIZE="160x90", PLAY_STEPS=steps, **{"PLAY_PAUSE_S": 30.0, **settings})
        made.append(inst)
        _, admin = create_annotator(inst.db, "boss", is_admin=True)
        _, ann = create_annotator(inst.db, "alice")
        return inst, inst.app.test_client(), bearer(admin), bearer(ann)
    yield make
    for inst in made:
        reg = inst.app.extensions.get("evalapp.play")
        if reg is not None:
            reg.close()

