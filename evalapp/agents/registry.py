"""The agent registry: who can make rollout videos, as data (name, kind, settings) plus the code of each kind.

The kinds are one table, ``KIND`` (name -> :class:`Kind`: settings, the policy that acts, its checks):
  ``groot``     a GROOT checkpoint, conditioned on the task's reference video, with the free-travel bias
                video and the condition scale lambda (paper appendix "Inference"); or one of its twins
                (``groot.config.GrootConfig.conditioning``): VPT(bc), which ignores the reference, or
                STEVE-1(visual), which is given the reference's last 16 frames.
  ``scripted``  the embedded world's expert for each task (``evalapp.sim.experts``).
  ``random``    seeded random button presses and camera turns: a floor every agent should beat.
  ``noop``      stands still: the other floor.
  ``python``    a researcher's own Python agent, ``package.module:factory`` (``evalapp.agents.protocol``).
  ``remote``    an agent served over HTTP/JSON by ``evalapp agent-serve`` or anything speaking its protocol
                (``evalapp.agents.wire``).
  ``imported``  videos only (made elsewhere and imported): cannot be rolled out.
  ``human``     a person playing the embedded world on /play (agent ``HUMAN``, ``evalapp.play.session``).

``GROOT``, ``VPT(bc)``, ``STEVE-1(visual)`` (the bundled checkpoints of groot/weights/, kind ``groot``),
``scripted``, ``random`` and ``noop`` exist as built-in agents of those names. Researchers add their own
from a settings file (TOML or JSON, one agent or a list under ``agents``) or from CLI options; the agent
(kind + settings) is stored in the ``agent`` table, so a job started from the web app finds it.
"""
from __future__ import annotations

import copy
import importlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

from groot.config import BUNDLED_WEIGHTS

from ..errors import InvalidInput
from ..suggest import did_you_mean

if TYPE_CHECKING:  # the store (SQLAlchemy) is imported by the functions that use it: `evalapp --help` lists
    from ..store.db import Database  # `agents add`'s kinds from this table without loading it
    from .policies import Policy
    from .references import References

Setting = tuple[tuple[type, ...], Any, str]  # (accepted types, default, why)


@dataclass(frozen=True)
class Kind:
    """One agent kind, as data: its settings, the code that acts (``policy``: "module:callable(spec, references)";
    None for a kind that only has videos) and the rules of its settings. Every question about a kind is answered
    from this table (``KIND``), so a new kind is one entry here and one policy class."""

    about: str
    settings: dict[str, Setting] = field(default_factory=dict)
    policy: Optional[str] = None
    check: Optional[Callable[[dict, Callable[[str], "AgentError"], Optional[Path], bool], None]] = None
    batch_of: Callable[[dict], int] = lambda settings: 1  # episodes one unit steps in lockstep
    sees_reference: Callable[[dict], bool] = lambda settings: False  # whether its episodes need reference videos
    cannot_run: Optional[Callable[[Sequence[str]], Optional[str]]] = None  # tasks -> why not, checked at start
    on_add: Optional[Callable[[dict], None]] = None  # settings -> raises AgentFailed; run by `evalapp agents add`


def _check_groot(out: dict, say: Callable[[str], "AgentError"], base_dir: Optional[Path], check_files: bool) -> None:
    ckpt = out.get("checkpoint") or str(bundled_groot_checkpoint())  # none given: the bundled trained model
    path = Path(ckpt).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    path = path.resolve()
    if check_files and not path.is_file():
        raise say(f"checkpoint {ckpt} not found (looked at {path})")
    out["checkpoint"] = str(path)
    if out["batch"] < 1 or out["batch"] > 64:
        raise say(f"batch must be between 1 and 64, got {out['batch']}")
    if out["cond_scale"] < 0:
        raise say(f"cond_scale must be >= 0, got {out['cond_scale']}")


def _check_random(out: dict, say: Callable[[str], "AgentError"], base_dir: Optional[Path], check_files: bool) -> None:
    for key in ("p_forward", "p_button", "p_inventory", "p_esc"):
        if not 0 <= out[key] <= 1:
            raise say(f"{key} must be between 0 and 1, got {out[key]}")
    if not 0 <= out["camera_deg"] <= 180:
        raise say(f"camera_deg must be between 0 and 180, got {out['camera_deg']}")


def _groot_sees_reference(settings: dict) -> bool:
    """A groot-kind checkpoint is given reference videos unless it is unconditioned (VPT(bc)); reads its config."""
    from groot.checkpoint import read_checkpoint

    return read_checkpoint(settings["checkpoint"])["config"]["conditioning"] != "none"


def check_experts(tasks: Sequence[str]) -> Optional[str]:
    """A message naming the tasks that have no scripted expert, or None."""
    from ..sim.experts import EXPERTS

    missing = [t for t in tasks if t not in EXPERTS]
    if missing:
        return (f"no scripted expert for {', '.join(missing)} (experts exist for: {', '.join(sorted(EXPERTS))})")
    return None


def _check_python(out: dict, say: Callable[[str], "AgentError"], base_dir: Optional[Path], check_files: bool) -> None:
    from .python_agent import check_python_settings

    check_python_settings(out, say, base_dir, check_files)


def _python_imports(settings: dict) -> None:
    from .python_agent import load_entry

    load_entry(settings["entry"], settings["path"])


def _check_remote(out: dict, say: Callable[[str], "AgentError"], base_dir: Optional[Path], check_files: bool) -> None:
    from .remote import check_remote_settings

    check_remote_settings(out, say)


_REFERENCE: Setting = ((bool,), True, "give the agent the task's reference video at reset (false: None)")
KIND: dict[str, Kind] = {
    "groot": Kind(
        "a GROOT checkpoint conditioned on the task's reference video, or one of its twins",
        {"checkpoint": ((str,), None, "path of a GROOT checkpoint (groot train / groot export); none: the bundled one"),
         "cond_scale": ((int, float), 1.5, "lambda of (1+l) f(o,g_goal) - l f(o,g_bias); paper ~1.5; 0 = no bias video"),
         "temperature": ((int, float, type(None)), None,
                         "extra sampling temperature on top of the checkpoint's own, which its heads apply (None: 1)"),
         "batch": ((int,), 8, "episodes stepped together through the model (one batched forward per step)"),
         "device": ((str,), "cpu", "torch device")},
        "evalapp.agents.policies:GrootPolicy", _check_groot, lambda s: int(s.get("batch", 1)), _groot_sees_reference),
    "scripted": Kind("the embedded world's expert of each task", {}, "evalapp.agents.policies:ScriptedPolicy",
                     cannot_run=check_experts),
    "random": Kind(
        "seeded random buttons and camera turns: a floor every agent should beat",
        {"p_forward": ((int, float), 0.5, "probability of holding forward each step"),
         "p_button": ((int, float), 0.08, "probability of pressing each other movement/attack/use button"),
         "camera_deg": ((int, float), 6.0, "largest camera turn per step, degrees"),
         "p_inventory": ((int, float), 0.01,
                         "probability of pressing inventory (opens the inventory, closes a screen)"),
         "p_esc": ((int, float), 0.03, "probability of pressing ESC (closes a screen)")},
        "evalapp.agents.policies:RandomPolicy", _check_random),
    "noop": Kind("stands still: the other floor", {}, "evalapp.agents.policies:NoopPolicy"),
    "python": Kind(
        "a researcher's Python agent: factory(**options) returns an object with reset(task, reference) and "
        "act(observation) (evalapp/agents/protocol.py)",
        {"entry": ((str,), None, "package.module:factory"),
         "options": ((dict,), {}, "keyword arguments of the factory"),
         "path": ((str, type(None)), None, "folder put first on sys.path to import the entry (default: the folder "
                                           "`agents add` ran in, or the settings file's)"),
         "batch": ((int,), 1, "episodes stepped together through reset_batch/act_batch (1: reset/act)"),
         "reference": _REFERENCE},
        "evalapp.agents.python_agent:PythonPolicy", _check_python, lambda s: int(s.get("batch", 1)),
        lambda s: bool(s.get("reference", True)), on_add=_python_imports),
    "remote": Kind(
        "an agent served over HTTP/JSON (evalapp agent-serve, docs/rollout.md \"Remote agents\")",
        {"url": ((str,), None, "http://host:port of the agent server"),
         "timeout": ((int, float), 10.0, "seconds to wait for each answer"),
         "retries": ((int,), 2, "tries after the first when the server does not answer (or answers 502-504)"),
         "frame": ((str,), "png", "how each frame is sent: png or raw (uint8 bytes)"),
         "reference": _REFERENCE},
        "evalapp.agents.remote:RemotePolicy", _check_remote, sees_reference=lambda s: bool(s.get("reference", True))),
    "imported": Kind("videos only (made elsewhere and imported): cannot be rolled out"),
    "human": Kind("a person playing the embedded world on /play (agent HUMAN, evalapp.play.session)"),
}
KINDS = tuple(KIND)
RUNNABLE = tuple(k for k, v in KIND.items() if v.policy is not None)
SETTINGS: dict[str, dict[str, Setting]] = {k: v.settings for k, v in KIND.items()}
BUILTIN = {"GROOT": "groot", "VPT(bc)": "groot", "STEVE-1(visual)": "groot", "scripted": "scripted",
           "random": "random", "noop": "noop"}  # agent name -> kind
# The paper's agents, shipped in groot/weights/ (how each was made: its README): GROOT, its behaviour-cloning twin
# VPT(bc) (the leaderboard's anchor) and its goal-image twin STEVE-1(visual); `make run` films all three. Their
# files are groot's (groot.config.BUNDLED_WEIGHTS), by the names groot takes them by.
BUNDLED_AS = {"GROOT": "bundled", "VPT(bc)": "bundled:vpt-bc", "STEVE-1(visual)": "bundled:steve1-visual"}
BUNDLED_FILES = {name: BUNDLED_WEIGHTS[key] for name, key in BUNDLED_AS.items()}  # agent name -> file name
# VPT(bc) has no goal input, so it gets no bias video either (its condition scale would change nothing). GROOT's
# and STEVE-1(visual)'s condition scales were each chosen on validation worlds (evaluate-agents --seed 1
# --episodes 5: GROOT best at 0.5, STEVE-1(visual) at 0.5 (0.311 against 0.272 at 1.0); groot/weights/README.md),
# not on the base-seed-0 worlds their claims are measured on.
BUILTIN_SETTINGS = {"VPT(bc)": {"cond_scale": 0}, "GROOT": {"cond_scale": 0.5}, "STEVE-1(visual)": {"cond_scale": 0.5}}
# the agents the demo set films and evaluate-agents measures: the bundled three and the two embedded baselines
PAPER_AGENTS = ("GROOT", "STEVE-1(visual)", "VPT(bc)", "scripted", "random")
HUMAN = "HUMAN"  # the agent of the episodes people play on /play: judged and ranked like any agent's videos
MAX_NAME = 120


def bundled_groot_checkpoint(agent: str = "GROOT") -> Path:
    """A trained small-preset checkpoint shipped with the groot package: GROOT's, or that of its twin ``agent``
    ("VPT(bc)", "STEVE-1(visual)"). How each was made: groot/weights/README.md."""
    import groot.config  # a module, not the package: a stray namespace "groot" folder cannot shadow __file__

    return Path(groot.config.__file__).resolve().parent / "weights" / BUNDLED_FILES[agent]


def builtin_spec(name: str, checkpoint: Optional[str] = None) -> AgentSpec:
    """The built-in agent ``name`` with its settings (the bundled twins point at their own checkpoints;
    ``checkpoint`` swaps a groot-kind one's for another file)."""
    settings = dict(BUILTIN_SETTINGS.get(name, {}))
    if name in BUNDLED_FILES:
        settings["checkpoint"] = checkpoint or str(bundled_groot_checkpoint(name))
    elif checkpoint is not None:
        raise AgentError(f"agent {name!r} is kind {BUILTIN[name]!r}: it has no checkpoint")
    return make_spec(name, BUILTIN[name], settings)


def sees_reference(spec: "AgentSpec") -> bool:
    """Whether the agent is given reference videos (its kind says: a conditioned GROOT checkpoint, not VPT(bc);
    python and remote agents unless their ``reference`` setting is false)."""
    return KIND[spec.kind].sees_reference(spec.settings)


class AgentError(InvalidInput):
    """A bad agent definition or name; the message says what and where."""


@dataclass(frozen=True)
class AgentSpec:
    """One agent: its name (what researchers call it), kind and settings (validated, defaults filled)."""

    name: str
    kind: str
    settings: dict = field(default_factory=dict)

    @property
    def runnable(self) -> bool:
        return self.kind in RUNNABLE

    @property
    def batch(self) -> int:
        """Episodes run in lockstep in one process (GROOT batches them through the model)."""
        return KIND[self.kind].batch_of(self.settings)


def make_spec(name: str, kind: str, settings: Optional[dict] = None, where: str = "", base_dir: Optional[Path] = None,
              check_files: bool = True) -> AgentSpec:
    """Validate an agent definition. ``where`` prefixes messages (a file name); relative checkpoint paths are
    resolved against ``base_dir`` (the settings file's folder)."""
    pre = f"{where}: " if where else ""
    if not isinstance(name, str) or not name.strip():
        raise AgentError(f"{pre}agent name must be a non-empty string")
    name = name.strip()
    if len(name) > MAX_NAME:
        raise AgentError(f"{pre}agent name {name[:30]!r}... is longer than {MAX_NAME} characters")
    if kind not in KINDS:
        raise AgentError(f"{pre}agent {name!r}: unknown kind {kind!r} (choose from {', '.join(KINDS)})"
                         f"{did_you_mean(kind, KINDS)}")
    allowed = KIND[kind].settings
    given = dict(settings or {})
    out = {}
    for key, value in given.items():
        if key not in allowed:
            known = ", ".join(allowed) or "none"
            raise AgentError(f"{pre}agent {name!r}: unknown setting {key!r} for kind {kind!r} "
                             f"(settings: {known}){did_you_mean(key, allowed)}")
        types = allowed[key][0]
        if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
            raise AgentError(f"{pre}agent {name!r}: setting {key!r} must be "
                             f"{' or '.join(t.__name__ for t in types if t is not type(None))}, got {value!r}")
        out[key] = value
    for key, (_, default, _why) in allowed.items():
        out.setdefault(key, copy.deepcopy(default))
    check = KIND[kind].check
    if check is not None:
        check(out, lambda message: AgentError(f"{pre}agent {name!r}: {message}"), base_dir, check_files)
    return AgentSpec(name, kind, out)


def load_agent_file(path: str | Path) -> list[AgentSpec]:
    """Agents from a TOML or JSON settings file: one table/object with ``name``, ``kind`` and the kind's
    settings, or a list of them under ``agents`` (``[[agents]]`` in TOML). Errors name the file."""
    path = Path(path)
    try:
        text = path.read_bytes()
    except OSError as e:
        raise AgentError(f"{path}: cannot read ({e.strerror or e})") from None
    try:
        if path.suffix.lower() == ".toml":
            import tomllib

            data = tomllib.loads(text.decode("utf-8"))
        elif path.suffix.lower() == ".json":
            data = json.loads(text.decode("utf-8"))
        else:
            raise AgentError(f"{path}: an agent settings file must end in .toml or .json")
    except (ValueError, UnicodeDecodeError) as e:
        raise AgentError(f"{path}: not valid {path.suffix[1:].upper()}: {e}") from None
    if isinstance(data, dict) and "agents" in data:
        entries = data["agents"]
        if not isinstance(entries, list):
            raise AgentError(f"{path}: 'agents' must be a list of agent tables")
    elif isinstance(data, dict) and "agent" in data and isinstance(data["agent"], dict):
        entries = [data["agent"]]
    else:
        entries = [data]
    specs = []
    for i, entry in enumerate(entries):
        where = f"{path} (agent {i + 1})" if len(entries) > 1 else str(path)
        if not isinstance(entry, dict):
            raise AgentError(f"{where}: each agent must be a table/object with name and kind")
        entry = dict(entry)
        name, kind = entry.pop("name", None), entry.pop("kind", None)
        if name is None or kind is None:
            raise AgentError(f"{where}: each agent needs 'name' and 'kind' (one of {', '.join(RUNNABLE)})")
        specs.append(make_spec(name, kind, entry, where=where, base_dir=path.parent))
    if not specs:
        raise AgentError(f"{path}: no agents defined")
    return specs


# ---------------------------------------------------------------------------------------------- the table

def save_agent(db: Database, spec: AgentSpec, replace: bool = False) -> int:
    """Store ``spec`` in the agent table (created, or updated when ``replace``). Returns the agent id.

    An existing agent of another kind (e.g. an imported one with videos) is never silently turned into
    something else: that is an error unless ``replace``.
    """
    from ..store.catalog import AgentConflict, save_agent_settings

    try:
        return save_agent_settings(db, spec.name, spec.kind, dict(spec.settings), replace=replace)
    except AgentConflict as e:
        raise AgentError(f"{e}; pass --replace to overwrite it") from None


def get_agent(db: Database, name: str, register: bool = True) -> AgentSpec:
    """The agent called ``name``: a stored one, or a built-in (``BUILTIN``: the bundled GROOT and its twins,
    ``scripted``, ``random``, ``noop``; stored on first use unless ``register`` is False: a check must not write).
    Unknown names get a "did you mean"; the settings are re-validated (a checkpoint that went missing since is a
    clear error)."""
    from ..store.catalog import agent_names, agent_settings

    row = agent_settings(db, name)
    if row is None:
        names = agent_names(db)
        if name in BUILTIN:
            spec = builtin_spec(name)
            if register:
                save_agent(db, spec)
            return spec
        raise AgentError(f"unknown agent {name!r}{did_you_mean(name, names + list(BUILTIN))} (built-in: "
                         f"{', '.join(BUILTIN)}; add another with `evalapp agents add NAME --kind groot --checkpoint "
                         "FILE` or --agent-file FILE)")
    kind, settings = row
    if kind not in KINDS:
        raise AgentError(f"agent {name!r}: unknown kind {kind!r} in the database (choose from {', '.join(KINDS)})")
    return make_spec(name, kind, settings, where=f"agent {name!r}")


def resolve_agents(db: Database, names: list[str], register: bool = True) -> list[AgentSpec]:
    """Specs for ``names``, each one runnable; raises AgentError naming the first bad one. Built-ins are stored
    on first use unless ``register`` is False."""
    specs = []
    for name in names:
        spec = get_agent(db, name, register)
        if not spec.runnable:
            raise AgentError(f"agent {name!r} is kind {spec.kind!r} (videos only): it cannot make rollouts")
        specs.append(spec)
    if len({s.name for s in specs}) != len(specs):
        raise AgentError("the same agent is listed twice")
    return specs


def list_runnable(db: Database) -> list[AgentSpec]:
    """Built-ins first, then stored runnable agents (for the web form)."""
    from ..store.catalog import agents_with_settings

    rows = agents_with_settings(db)
    out = {n: AgentSpec(n, k, {}) for n, k in BUILTIN.items()}
    for name, kind, settings in rows:
        if kind in RUNNABLE:
            out[name] = AgentSpec(name, kind, dict(settings))
    return list(out.values())


def agent_listing(db: Database) -> list[dict]:
    """Every agent ``evalapp rollout --agents`` can name or the store holds: the stored ones (id, name, kind, videos,
    tasks) and the built-ins not stored yet (id None, no videos), each with ``files``, the checkpoint it runs
    (groot kind) or None, and ``builtin``. Sorted by name."""
    from ..store.catalog import agents_with_settings, list_agents

    settings = {name: dict(st) for name, _kind, st in agents_with_settings(db)}
    rows = {r["name"]: {**r, "builtin": r["name"] in BUILTIN} for r in list_agents(db)}
    for name, kind in BUILTIN.items():
        if name not in rows:
            rows[name] = {"id": None, "name": name, "kind": kind, "videos": 0, "tasks": 0, "created_at": None,
                          "builtin": True}
            settings[name] = builtin_spec(name).settings if name in BUNDLED_FILES else {}
    for name, r in rows.items():
        r["files"] = settings.get(name, {}).get("checkpoint")
    return [rows[n] for n in sorted(rows)]


def make_policy(spec: AgentSpec, references: Optional["References"] = None) -> "Policy":
    """The policy of ``spec``'s kind (``KIND[kind].policy``, "module:callable", imported when first needed)."""
    where = KIND[spec.kind].policy
    if where is None:
        raise AgentError(f"agent {spec.name!r} of kind {spec.kind!r} cannot act (videos only)")
    module, attr = where.split(":")
    return getattr(importlib.import_module(module), attr)(spec, references)
