"""Where the running server answers, so that every link the CLI prints points at it.

`evalapp serve` / `up` write ``INSTANCE/server.json`` (``{"url", "pid"}``) when they start serving and remove it
when they stop; ``annotator add|link|enable`` and ``study link`` then print links on that address. A file left by a
server that died (its pid is gone) is ignored. Without a running server, or with ``--url``, the link says which
address it assumes.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Optional

import click

__all__ = ["DEFAULT_URL", "SERVER_FILE", "record_server", "forget_server", "running_url", "link_base"]

DEFAULT_URL = "http://127.0.0.1:5000"
SERVER_FILE = "server.json"


def record_server(instance: str | Path, url: str) -> None:
    path = Path(instance) / SERVER_FILE
    tmp = path.with_name(f".{SERVER_FILE}.{os.getpid()}")
    tmp.write_text(json.dumps({"url": url, "pid": os.getpid()}))
    os.replace(tmp, path)


def forget_server(instance: str | Path) -> None:
    """Remove the file if this process wrote it (another process of the same server may still serve)."""
    path = Path(instance) / SERVER_FILE
    try:
        if json.loads(path.read_text()).get("pid") == os.getpid():
            path.unlink()
    except (OSError, ValueError, AttributeError):
        pass


def _alive(pid: object) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: it exists
        return True
    return True


def running_url(instance: str | Path) -> Optional[str]:
    """The address a live server of this instance recorded, or None."""
    try:
        data = json.loads((Path(instance) / SERVER_FILE).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("url"), str) or not _alive(data.get("pid")):
        return None
    return data["url"]


def link_base(instance: str | Path, url: Optional[str]) -> str:
    """``url`` if given, else the running server's address, else the default, saying so on stderr."""
    if url:
        return url
    found = running_url(instance)
    if found:
        return found
    click.echo(f"(no running server of this instance found: the link assumes {DEFAULT_URL}; pass --url for "
               "another address)", err=True)
    return DEFAULT_URL
