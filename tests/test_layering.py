"""The layering rules of ../shared/ARCHITECTURE.md and the README, checked on the source: only evalapp/store talks
SQL, nothing imports the web layer, the ratings are arrays in and arrays out, groot stands alone, the domain layer
(evalapp/arena) has neither SQL nor Flask, the store neither rules nor Flask, and the web reaches the database only
through arena and store functions.

Imports are read with ``ast`` (relative ones resolved against the module's package), anywhere in a module - inside
functions too, which is where a lazy import would hide."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imports(path: Path):
    """(line, absolute module name) of every import in ``path``."""
    rel = path.relative_to(ROOT).with_suffix("")
    package = list(rel.parts[:-1])  # the package a relative import starts from (also for an __init__.py)
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield node.lineno, mod
            for alias in node.names:  # "from . import models" names a module too
                yield node.lineno, f"{mod}.{alias.name}"


def _violations(folders, banned, allowed_under=()):
    out = []
    for folder in folders:
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if any(rel.startswith(a) for a in allowed_under):
                continue
            for line, mod in _imports(path):
                if any(mod == b or mod.startswith(b + ".") for b in banned):
                    out.append(f"{rel}:{line} imports {mod}")
    return out


def test_the_import_reader_sees_relative_and_lazy_imports():
    pkg = ROOT / "evalapp" / "rollout" / "register.py"
    mods = {m for _, m in _imports(pkg)}
    assert "evalapp.store.rollouts" in mods  # "from ..store.rollouts import ..." resolved
    lazy = {m for _, m in _imports(ROOT / "evalapp" / "cli" / "instance.py")}
    assert "evalapp.store.db" in lazy  # imported inside functions only


@pytest.mark.parametrize("rule,folders,banned,allowed", [
    ("only evalapp/store talks SQL", ["evalapp"], ["sqlalchemy", "alembic", "evalapp.store.models"],
     ["evalapp/store/"]),
    ("nothing imports the web layer", ["evalapp", "groot"], ["evalapp.web"], ["evalapp/web/", "evalapp/__init__.py"]),
    ("ratings: no Flask, no SQL, no store", ["evalapp/ratings"], ["flask", "sqlalchemy", "evalapp.store"], []),
    ("groot imports nothing from evalapp", ["groot"], ["evalapp"], []),
    ("the domain layer: no Flask, no SQL", ["evalapp/arena"],
     ["flask", "werkzeug", "sqlalchemy", "alembic", "evalapp.store.models"], []),
    ("the store: SQL only, no rules, no web", ["evalapp/store"], ["evalapp.ratings", "evalapp.arena", "flask"], []),
    ("the web goes through the arena or store functions", ["evalapp/web"], ["sqlalchemy", "evalapp.store.models"],
     []),
])
def test_layering(rule, folders, banned, allowed):
    bad = _violations(folders, banned, allowed)
    assert not bad, f"{rule}:\n" + "\n".join(bad)


def test_the_store_imports_neither_the_world_nor_the_files():
    """evalapp/store keeps rows: it imports neither the world (evalapp.sim) nor the files (evalapp.media, the
    serving format and the content-addressed video store) nor the file formats (evalapp.formats), nor the layers
    above it that step a world (agents, rollout) or answer a user (cli).

    Where a query needs a media fact, the caller passes it in instead: the serving format's key
    (``judgeable_videos(..., fmt)``, ``count_in_other_format(db, fmt)``) and frame rate (``vote_rules(..., fps)``),
    and a stored file's place, hash and probe as the column values ``StoredVideo.columns()`` gives. Actions are
    written from anything shaped like a Trajectory (``video_actions.Actions``) and read back as the store's own
    ``ActionsRow``. So the store never learns a path layout or a codec, and a change of format is a media change."""
    bad = _violations(["evalapp/store"], ["evalapp.sim", "evalapp.media", "evalapp.formats", "evalapp.agents",
                                          "evalapp.rollout", "evalapp.cli", "groot"])
    assert not bad, "the store imports the world, the files or a layer above:\n" + "\n".join(bad)


def test_every_store_module_talks_sql():
    """A module in evalapp/store imports SQLAlchemy, Alembic or the store's own models or engine (``db``): code
    without SQL (files, formats, checks) lives in evalapp/media, evalapp/formats or evalapp/arena. Package
    ``__init__`` files (a docstring) are not modules of their own."""
    talks = ("sqlalchemy", "alembic", "evalapp.store.models", "evalapp.store.db")
    silent = [path.relative_to(ROOT).as_posix() for path in sorted((ROOT / "evalapp" / "store").rglob("*.py"))
              if path.name != "__init__.py"
              and not any(mod == t or mod.startswith(t + ".") for _, mod in _imports(path) for t in talks)]
    assert not silent, "store modules without SQL:\n" + "\n".join(silent)


@pytest.mark.parametrize("folder", ["evalapp/media", "evalapp/formats"])
def test_files_and_formats_talk_no_sql(folder):
    """evalapp/media and evalapp/formats read and write files only: no SQL and nothing of the store (its rows come
    in as arguments), no Flask, no rules of the arena."""
    bad = _violations([folder], ["sqlalchemy", "alembic", "evalapp.store", "flask", "werkzeug", "evalapp.arena"])
    assert not bad, f"{folder} imports SQL, the store, the web or the arena:\n" + "\n".join(bad)
