"""The layering rules of ../shared/ARCHITECTURE.md and the README, checked on the source: only evalapp/store talks
SQL, nothing imports the web layer, the ratings are arrays in and arrays out, groot stands alone, the domain layer
(evalapp/arena) has neither SQL nor Flask, the store neither rules nor Flask, and the web reaches the database only
through arena and store functions.

Imports are read with ``ast`` (relative ones resolved against the module's package), anywhere in a module - inside
functions too, which is where a lazy import would hide."""
import ast
import builtins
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
    pkg = ROOT / "evalapp" / "rollout" / "video.py"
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


# --------------------------------------------------------------------------- errors: the project's base only

BUILTIN_ERRORS = {name for name, obj in vars(builtins).items()
                  if isinstance(obj, type) and issubclass(obj, BaseException)} - {"Exception", "BaseException"}
PROJECT_BASES = {"EvalappError", "GrootError"}  # evalapp/errors.py, groot/errors.py


def _class_bases():
    """{class name: (set of its bases' names, "path:line")} of every class in evalapp/ and groot/ (a base written
    ``errors.InvalidInput`` counts as ``InvalidInput``)."""
    out = {}
    for folder in ("evalapp", "groot"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                if isinstance(node, ast.ClassDef):
                    names = {b.attr if isinstance(b, ast.Attribute) else getattr(b, "id", "") for b in node.bases}
                    known, _ = out.get(node.name, (set(), ""))
                    out[node.name] = (known | names, f"{path.relative_to(ROOT).as_posix()}:{node.lineno}")
    return out


def _ancestors(name, bases, seen=None):
    seen = set() if seen is None else seen
    for base in bases.get(name, (set(), ""))[0]:
        if base not in seen:
            seen.add(base)
            _ancestors(base, bases, seen)
    return seen


def test_errors_derive_from_the_project_base_only():
    """No class is both a project error (EvalappError, GrootError) and a builtin exception (ValueError, KeyError...):
    a caller catches the project's kind, never a builtin one by accident."""
    bases = _class_bases()
    assert {"InvalidInput", "NoStudy", "CheckpointError"} <= {n for n in bases if _ancestors(n, bases) & PROJECT_BASES}
    bad = [f"{where} class {name} derives from {', '.join(sorted(_ancestors(name, bases) & BUILTIN_ERRORS))}"
           for name, (_, where) in sorted(bases.items())
           if _ancestors(name, bases) & PROJECT_BASES and _ancestors(name, bases) & BUILTIN_ERRORS]
    assert not bad, "\n".join(bad)


# --------------------------------------------------------------------------- tests: shared pieces live in helpers

def test_no_test_module_imports_a_test_module_and_helpers_import_no_tests():
    """What two test modules share lives in tests/helpers/ (or a conftest.py): a test module imported by another
    would run its tests' module-level code twice and tie two areas' tests together; helpers import only helpers."""
    bad = []
    for path in sorted((ROOT / "tests").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        for line, mod in _imports(path):
            parts = mod.split(".")
            if parts[0] != "tests":
                continue
            if any(p.startswith("test_") for p in parts[1:]):
                bad.append(f"{rel}:{line} imports the test module {mod}")
            elif rel.startswith("tests/helpers/") and parts[1:2] != ["helpers"] and len(parts) > 1:
                bad.append(f"{rel}:{line} (a helper) imports {mod}")
    assert not bad, "\n".join(bad)
