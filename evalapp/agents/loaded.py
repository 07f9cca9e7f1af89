"""Objects an agent kind loads once per process (a GROOT checkpoint, a researcher's model), kept in a bounded
least-recently-used table so a long-lived worker that meets many agents does not keep every model it ever loaded."""
from __future__ import annotations

from collections import OrderedDict
from typing import Any, Callable, Hashable


def kept(cache: OrderedDict, key: Hashable, make: Callable[[], Any], limit: int) -> Any:
    """``cache[key]``, made by ``make()`` when missing; the least recently used entries go past ``limit``."""
    if key not in cache:
        cache[key] = make()
        while len(cache) > limit:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return cache[key]
