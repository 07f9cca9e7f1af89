"""No 500 from any input (issue 15): every route of the app (``app.url_map``: a new route is fuzzed without touching
this file), every method it takes, as an admin, an annotator and a signed-out visitor, each input its handler reads
(recorded on a valid request built from the pages' own forms and links) replaced in turn by hostile values, plus
query strings and bodies no form would send and an oversized body. Zero 5xx; every 4xx leaves every table of the
SQLite file as it was; a body over MAX_CONTENT_LENGTH is a 413. How the baselines are found: tests/helpers/fuzzer.py;
the corpus: tests/helpers/fuzz.py."""
from __future__ import annotations

import pytest

from tests.helpers import fuzz
from tests.helpers.fuzzer import Probe, build

# The sweep puts the database back after every request that wrote by restoring a SQLite backup (tests/helpers/
# fuzz.py Snapshot), which has no PostgreSQL counterpart here; what PostgreSQL refuses that SQLite takes (NUL bytes,
# ids past its 32-bit integer) is tested on both backends by tests/web/test_web_values.py.
pytestmark = pytest.mark.sqlite_only

@pytest.fixture
def fuzzer(arena, tmp_path):
    return build(arena, tmp_path)


def _baselines_reach_the_handlers(fuzzer):
    """The sweep is only as good as its valid requests: as the admin, every route's baseline reaches its handler
    (no sign-in or CSRF refusal), and the annotator's judgment baseline is stored (201)."""
    stopped = []
    for target in fuzzer.targets():
        for base in fuzzer.baselines(target):
            status = fuzzer.send("admin", target, base, Probe("baseline"))
            body = fuzzer.last.get_data()
            if status == 401 or any(m in body for m in (b"CSRF", b"this page is for admins")):
                stopped.append(f"{target.name} {base.path_args} -> {status}")
    assert not stopped, stopped
    judgment = next(t for t in fuzzer.targets() if t.rule.endpoint == "judge.api_judgments" and t.method == "POST")
    assert fuzzer.send("annotator", judgment, fuzzer.baselines(judgment)[-1], Probe("baseline")) == 201


def test_every_route_survives_the_core_corpus(fuzzer):
    _baselines_reach_the_handlers(fuzzer)
    fuzzer.sweep(fuzz.CORE, full=False)
    print(f"{fuzzer.sent} requests")
    assert not fuzzer.failures, fuzzer.report()


@pytest.mark.slow
def test_every_route_survives_the_whole_corpus(fuzzer):
    _baselines_reach_the_handlers(fuzzer)
    fuzzer.sweep(fuzz.CORPUS, full=True)
    print(f"{fuzzer.sent} requests")
    assert not fuzzer.failures, fuzzer.report()
