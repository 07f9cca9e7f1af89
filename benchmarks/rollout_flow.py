"""The path of one `evalapp rollout` through the rooms of the house, traced: which room calls which, in order.

Runs ``evalapp rollout --agents GROOT --tasks collect_wood --episodes 2 --steps 20 --workers 1`` in this process on a
fresh instance (one worker: every call is seen) under ``sys.setprofile``, and keeps each call from one room of
ours to another (a room is a sub-package, tests/helpers/import_graph.py; floors are the rooms' order in the import
graph, the ground floor importing nothing of ours). The per-step and per-episode repetition is folded: a (caller
function, callee function) pair is kept once, at its first call. Printed:

- the flow: the rooms the calls of the rollout's own rooms (evalapp.cli, evalapp.rollout) enter, in order (groot
  counted as one room; the ground floor's single modules - config, clock, errors - are no stage);
- *climbs*: calls into a room on a higher floor than the caller's (a callback, or a method of an object handed
  down, that runs back up);
- *returns*: calls into a room that is already on the call stack below the caller, i.e. the flow coming back to
  a room it had left to go deeper (a room entered again after the call into it has returned is not one).

    .venv/bin/python benchmarks/rollout_flow.py
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import networkx as nx
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.helpers.import_graph import file_graph, room, room_graph  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FLOW_ROOMS = ("evalapp.cli", "evalapp.rollout")


def _module(frame) -> str | None:
    name = frame.f_globals.get("__name__", "")
    return name if name.split(".")[0] in ("evalapp", "groot") else None


def trace_rollout(instance: Path) -> list[tuple[str, str, str, str, bool]]:
    """(caller room, caller function, callee room, callee function, whether the callee's room is on the stack
    below the caller) of each first cross-room call."""
    from evalapp.cli import main

    seen, calls = set(), []

    def rooms_below(frame) -> set:
        out, f = set(), frame
        while f is not None:
            m = _module(f)
            if m:
                out.add(room(m))
            f = f.f_back
        return out

    def profile(frame, event, _arg):
        if event != "call":
            return
        callee = _module(frame)
        back = frame.f_back
        caller = _module(back) if back is not None else None
        if not callee or not caller:
            return
        rc, re_ = room(caller), room(callee)
        if rc == re_:
            return
        key = (caller, back.f_code.co_qualname, callee, frame.f_code.co_qualname)
        if key not in seen:
            seen.add(key)
            again = re_ in rooms_below(back.f_back)
            calls.append((rc, f"{caller}.{back.f_code.co_qualname}", re_, f"{callee}.{frame.f_code.co_qualname}",
                          again))

    runner = CliRunner()
    env = {"EVALAPP_INSTANCE": str(instance)}
    assert runner.invoke(main, ["init"], env=env).exit_code == 0
    sys.setprofile(profile)
    try:
        result = runner.invoke(main, ["rollout", "--agents", "GROOT", "--tasks", "collect_wood", "--episodes", "2",
                                      "--steps", "20", "--workers", "1", "--quiet"], env=env)
    finally:
        sys.setprofile(None)
    if result.exit_code != 0:
        raise SystemExit(f"the rollout failed: {result.output}")
    return calls


def _stage(name: str) -> str | None:
    """The room a call of the flow enters, as a stage of the flow: groot is one; the ground floor's single modules
    (config, clock, errors, names, suggest) are read by everyone and are no stage; nor are the flow's own rooms."""
    if name.startswith("groot"):
        return "groot"
    if name in FLOW_ROOMS or (name.count(".") == 1 and not (ROOT / name.replace(".", "/")).is_dir()):
        return None
    return name


def main() -> None:
    rooms = room_graph(file_graph())
    floor = {}
    if nx.is_directed_acyclic_graph(rooms):
        for level, names in enumerate(nx.topological_generations(rooms.reverse())):
            floor.update(dict.fromkeys(names, level))
    with tempfile.TemporaryDirectory() as tmp:
        calls = trace_rollout(Path(tmp) / "instance")
    climbs = [c for c in calls if floor and floor.get(c[2], 0) > floor.get(c[0], 0)]
    flow = []
    for rc, _f, re_, _g, _again in calls:
        stage = _stage(re_)
        if rc in FLOW_ROOMS and stage and (not flow or flow[-1] != stage):
            flow.append(stage)
    returns = [c for c in calls if c[4]]
    print("floors:", "unknown (the rooms import in a loop)" if not floor else
          " | ".join(f"{k}: {', '.join(sorted(n for n, v in floor.items() if v == k))}"
                     for k in range(max(floor.values()) + 1)))
    print("flow:", " -> ".join(flow))
    print(f"cross-room calls (first of each pair): {len(calls)}")
    print(f"climbs (calls into a higher floor): {len(climbs)}")
    for c in climbs:
        print(f"  {c[1]} -> {c[3]}")
    print(f"returns (calls into a room already on the stack): {len(returns)}")
    for c in returns:
        print(f"  {c[1]} -> {c[3]}")


if __name__ == "__main__":
    main()
