"""Concurrent annotators through the real app: nothing lost, nothing doubled."""
from __future__ import annotations

import threading

from sqlalchemy import func, select

from evalapp.store.models import Assignment, Judgment
from tests.helpers.arena import bearer, signed_in

THREADS, PER_THREAD = 8, 200


def test_8_threads_x_200_judgments_keep_all_1600(empty_arena, video_pool):
    # 4 agents x 3 tasks x 4 videos: 3 x 6 x 16 = 288 distinct pairs per annotator (>= 200 needed)
    empty_arena.add_videos(video_pool, agents=("GROOT", "VPT(bc)", "STEVE-1", "random"),
                           tasks=("collect_wood", "build_snow_golems", "combat_enemies"), per=4)
    app = empty_arena.app
    clients = []
    for i in range(THREADS):
        _, token = empty_arena.annotator(f"ann{i}")
        if i % 2:  # half sign in with the cookie (CSRF header), half use Bearer tokens
            c = signed_in(app, token)
            clients.append((c, {"X-CSRFToken": c.csrf}))
        else:
            clients.append((app.test_client(), bearer(token)))

    errors, created, repeated = [], [0] * THREADS, [0] * THREADS
    start = threading.Barrier(THREADS)

    def annotate(i):
        c, headers = clients[i]
        start.wait()
        try:
            for n in range(PER_THREAD):
                pair = c.get("/api/next", headers=headers).get_json()
                if pair.get("assignment") is None:
                    errors.append((i, n, "ran out of pairs", pair))
                    return
                body = {"assignment": pair["assignment"], "outcome": ("left", "right")[n % 2]}
                r = c.post("/api/judgments", json=body, headers=headers)
                if r.status_code != 201:
                    errors.append((i, n, r.status_code, r.get_json()))
                    return
                created[i] += 1
                if n % 10 == 0:  # a retry of the same answer stores nothing new
                    r2 = c.post("/api/judgments", json=body, headers=headers)
                    if r2.status_code != 200 or r2.get_json()["judgment"]["id"] != r.get_json()["judgment"]["id"]:
                        errors.append((i, n, "repeat", r2.status_code))
                    repeated[i] += 1
        except Exception as e:  # noqa: BLE001 - report, do not hang the barrier
            errors.append((i, "exception", repr(e)))

    threads = [threading.Thread(target=annotate, args=(i,)) for i in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=170)
    assert not errors, errors[:5]
    assert sum(created) == THREADS * PER_THREAD

    with empty_arena.db.session() as s:
        assert s.scalar(select(func.count(Judgment.id))) == THREADS * PER_THREAD
        assert s.scalar(select(func.count(func.distinct(Judgment.assignment_id)))) == THREADS * PER_THREAD
        per_annotator = dict(s.execute(select(Judgment.annotator_id, func.count()).group_by(Judgment.annotator_id)).all())
        assert sorted(per_annotator.values()) == [PER_THREAD] * THREADS
        # each annotator's pairs are distinct (in either order)
        pairs = s.execute(select(Assignment.annotator_id, Assignment.left_video_id, Assignment.right_video_id)).all()
        keys = [(a, frozenset((lv, rv))) for a, lv, rv in pairs]
        assert len(keys) == len(set(keys)) == THREADS * PER_THREAD
