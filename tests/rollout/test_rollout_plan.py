"""A rollout's plan on a real SQLite instance: one read of the store, what it skips and remakes, the references it
asks for, its units; which backend a run gets. The filming itself is tested end to end in test_rollout_cli.py."""
from __future__ import annotations

import pytest
from sqlalchemy import event

from evalapp.agents.references import BIAS
from evalapp.agents.registry import resolve_agents
from evalapp.agents.seeds import world_seed
from evalapp.rollout.backends import Inline, ProcessPool, Ray, backend_for
from evalapp.rollout.execute import plan_rollout, run_rollout
from evalapp.rollout.runner import RolloutError

TASKS = ["collect_wood", "collect_dirt"]


def _statements(db):
    """(connection, statement) of each SQL statement the database runs until stopped (a real engine event)."""
    seen: list[tuple] = []

    def record(conn, cursor, statement, *args):
        seen.append((conn, statement))
    event.listen(db.engine, "before_cursor_execute", record)
    return seen, lambda: event.remove(db.engine, "before_cursor_execute", record)


def test_the_plan_is_one_read_and_skips_what_is_stored(make_instance):
    inst = make_instance()
    noop = resolve_agents(inst.db, ["noop"])
    run_rollout(inst.db, inst.video_dir, inst.folder / "references", noop, ["collect_wood"], 1, 3, size=(64, 36))
    specs = resolve_agents(inst.db, ["noop", "random"])
    seen, stop = _statements(inst.db)
    try:
        plan = plan_rollout(inst.db, specs, TASKS, 2, 3, size=(64, 36))
    finally:
        stop()
    queries = [s.split()[0].upper() for _, s in seen if s.split()[0].upper() not in ("BEGIN", "COMMIT", "ROLLBACK")]
    assert queries == ["SELECT"] * 3  # the tasks, the present videos, their lengths
    assert len({id(conn) for conn, _ in seen}) == 1  # in one session (the connections are kept alive in ``seen``)
    assert plan.planned == 8 and plan.skipped == 1
    assert ("noop", "collect_wood", world_seed(0, "collect_wood", 0), 0) not in {e.key() for e in plan.todo}
    assert plan.lengths["collect_wood"] == {3: {"noop": 1}}
    forced = plan_rollout(inst.db, specs, TASKS, 2, 3, size=(64, 36), force=True)
    assert forced.skipped == 0 and len(forced.todo) == 8
    assert [len(eps) for _, eps in plan.units()] == [1] * 7 and plan.references() == []


def test_the_plan_names_the_references_of_its_conditioned_agents(make_instance):
    inst = make_instance()
    specs = resolve_agents(inst.db, ["GROOT", "VPT(bc)", "random"])
    plan = plan_rollout(inst.db, specs, TASKS, 1, 3)
    assert plan.references() == ["collect_dirt", "collect_wood", BIAS]  # GROOT's; VPT(bc) and random see none
    # one batched unit per GROOT-kind agent (batch 8), one episode a unit for the others; the largest first
    assert [(spec.name, len(eps)) for spec, eps in plan.units()] == [("GROOT", 2), ("VPT(bc)", 2), ("random", 1),
                                                                     ("random", 1)]


def test_a_plan_refuses_tasks_the_database_lacks(make_instance):
    inst = make_instance()
    with pytest.raises(RolloutError, match="tasks build_a_moon are not in the database; run `evalapp init` first"):
        plan_rollout(inst.db, resolve_agents(inst.db, ["noop"]), ["collect_wood", "build_a_moon"], 1, 3)


def test_the_backend_a_run_gets():
    assert isinstance(backend_for("local", 1, 10), Inline)
    assert isinstance(backend_for("local", 4, 1), Inline)  # no more processes than units
    pool = backend_for("local", 4, 3)
    assert isinstance(pool, ProcessPool) and pool.workers == 3
    assert isinstance(backend_for("ray", 1, 3, "auto"), Ray)
    with pytest.raises(RolloutError, match="unknown rollout backend 'dask'"):
        backend_for("dask", 1, 3)
