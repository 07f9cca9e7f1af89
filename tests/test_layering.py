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


# groot's inference side: what GrootAgent needs to load a checkpoint and act. It imports no training code, neither
# directly nor through another groot module (every groot module it imports is on this list too).
GROOT_INFERENCE = ["groot/agent.py", "groot/model.py", "groot/backbone.py", "groot/config.py", "groot/actions.py",
                   "groot/checkpoint.py", "groot/frames.py", "groot/errors.py"]
GROOT_TRAINING = ["groot.train", "groot.losses", "groot.data", "groot.experiments"]


def _groot_modules(path: Path) -> set[str]:
    """The groot modules ``path`` imports ("from . import actions" and "from .model import Groot" both name one)."""
    known = {p.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".") for p in (ROOT / "groot").rglob("*.py")}
    return {mod for _, mod in _imports(path) if mod in known}


@pytest.mark.parametrize("path", GROOT_INFERENCE)
def test_groot_inference_imports_no_training_code(path):
    bad = [f"{path}:{line} imports {mod}" for line, mod in _imports(ROOT / path)
           if any(mod == b or mod.startswith(b + ".") for b in GROOT_TRAINING)]
    assert not bad, "groot.agent imports no training code:\n" + "\n".join(bad)
    inference = {p[:-3].replace("/", ".") for p in GROOT_INFERENCE}
    assert _groot_modules(ROOT / path) <= inference, "imports a groot module the inference list does not hold"


def test_the_groot_rule_sees_training_imports():
    assert "groot.train" in _groot_modules(ROOT / "groot" / "experiments" / "levers.py")
    assert {"groot.model", "groot.checkpoint", "groot.frames", "groot.actions"} <= _groot_modules(ROOT / "groot" / "agent.py")


def _step_calls(path: Path):
    """(line, source) of every call of an attribute named ``step`` in ``path``: ``env.step(a)``,
    ``self.env.step(a)``, ``envs[i].step(a)`` and ``e.step(a)`` alike."""
    text = path.read_text()
    for node in ast.walk(ast.parse(text, filename=str(path))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "step":
            yield node.lineno, ast.get_source_segment(text, node)


def test_the_step_reader_sees_a_world_being_stepped():
    calls = [src for _, src in _step_calls(ROOT / "evalapp" / "agents" / "episodes.py")]
    assert calls == ["env.step(action)"]  # step_world: the one step of run_episodes and of human play


def test_only_the_agents_step_a_world():
    """Outside evalapp/agents and evalapp/sim no module of evalapp calls ``.step(...)`` at all: a world is stepped
    through ``evalapp.agents.episodes.run_episodes`` (or ``step_world``, for human play's one action at a time). The
    rule is on the call, not on what the world is called, so a new episode loop is caught whatever its variable's
    name; nothing else in evalapp has a ``step`` method to call (an optimizer's lives in groot)."""
    bad = []
    for path in sorted((ROOT / "evalapp").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(("evalapp/agents/", "evalapp/sim/")):
            continue
        bad += [f"{rel}:{line} {src}" for line, src in _step_calls(path)]
    assert not bad, "a world stepped outside evalapp/agents:\n" + "\n".join(bad)


def test_the_world_knows_nothing_of_agents():
    """evalapp/sim is an environment with MineRL's interface: it imports no agent, rollout, play, research or model
    code."""
    bad = _violations(["evalapp/sim"], ["evalapp.agents", "evalapp.rollout", "evalapp.play", "evalapp.research",
                                        "groot"])
    assert not bad, "the world imports agents:\n" + "\n".join(bad)


@pytest.mark.parametrize("rule,folders,banned,allowed", [
    ("nothing imports the CLI: its one way in is the entry point", ["evalapp", "groot"], ["evalapp.cli"],
     ["evalapp/cli/"]),
    ("commands (click, argparse) live in evalapp/cli and groot/cli.py", ["evalapp", "groot"], ["click", "argparse"],
     ["evalapp/cli/", "groot/cli.py"]),
])
def test_commands_live_in_the_cli(rule, folders, banned, allowed):
    bad = _violations(folders, banned, allowed)
    assert not bad, f"{rule}:\n" + "\n".join(bad)


def test_the_entry_points_are_the_cli_modules():
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"evalapp": "evalapp.cli:main", "groot": "groot.cli:main"}


def test_the_store_imports_neither_the_world_nor_the_files():
    """evalapp/store keeps rows: it imports neither the world (evalapp.sim) nor the files (evalapp.media, the
    serving format and the content-addressed video store) nor the file formats (evalapp.formats), nor the layers
    above it that step a world (agents, rollout) or answer a user (cli).

    Where a query needs a media fact, the caller passes it in instead: the serving format's key
    (``judgeable_videos(..., fmt)``, ``count_in_other_format(db, fmt)``) and frame rate (``vote_rules(..., fps)``),
    and a stored file's place, hash and probe as the column values ``StoredVideo.columns()`` gives. Actions are
    written as plain values (``video_actions.ActionsValues``) and read back as the store's own ``ActionsRow``. So
    the store never learns a path layout or a codec, and a change of format is a media change."""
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
