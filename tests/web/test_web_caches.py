"""The per-process caches behind pair serving: bounded (least recently used first out), owned per database."""
from __future__ import annotations

import pytest

from evalapp.arena.cache import Bounded, forget, serving_cache


def test_bounded_drops_the_least_recently_used_entry():
    c = Bounded(2)
    c.put("a", 1)
    c.put("b", 2)
    assert c.get("a") == 1  # "a" is now the most recently used
    c.put("c", 3)
    assert "b" not in c and c.get("a") == 1 and c.get("c") == 3 and len(c) == 2
    assert c.setdefault("a", lambda: 9) == 1 and c.setdefault("d", lambda: 4) == 4
    assert "c" not in c and len(c) == 2
    with pytest.raises(ValueError):
        Bounded(0)


def test_serving_cache_is_one_per_database_and_forgotten_on_request():
    class Db:  # any object: the cache is keyed by the Database object itself (weakly)
        pass

    a, b = Db(), Db()
    assert serving_cache(a) is serving_cache(a) and serving_cache(a) is not serving_cache(b)
    first = serving_cache(a)
    forget(a)
    assert serving_cache(a) is not first
