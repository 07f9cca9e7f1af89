"""The shape of the house drawn from its imports (tests/helpers/import_graph.py): the rooms stand on floors, each
importing only rooms below it, and the one circle of files is the world's own (evalapp/sim: the environment and the
modules it composes call back into one another by design: a player acts in a world that moves the player)."""
import networkx as nx

from tests.helpers.import_graph import circles, file_graph, room, room_graph


def test_the_reader_sees_lazy_and_relative_imports():
    files = file_graph()
    assert files.has_edge("evalapp.sim.env", "evalapp.sim.clock")  # "from .clock import Clock"
    assert files.has_edge("evalapp.sim.env", "evalapp.sim.fluids")  # "from . import fluids"
    assert not files.has_edge("evalapp.rollout.execute", "evalapp.store.db")  # only under TYPE_CHECKING there
    assert nx.is_directed_acyclic_graph(nx.DiGraph([("a", "b")]))
    assert circles(nx.DiGraph([("a", "b"), ("b", "a"), ("b", "c")])) == [["a", "b"]]
    assert room("evalapp.store.models") == "evalapp.store" and room("evalapp.config") == "evalapp.config"


def test_no_import_runs_back_up_a_floor():
    rooms = room_graph(file_graph())
    loops = circles(rooms)
    detail = []
    for loop in loops:
        inside = set(loop)
        detail += [f"  {a} -> {b}: {', '.join(d['via'][:3])}" for a, b, d in rooms.edges(data=True)
                   if a in inside and b in inside]
    assert not loops, "rooms importing one another (one of each pair runs back up):\n" + "\n".join(detail)


def test_the_one_circle_of_files_is_the_worlds():
    found = circles(file_graph())
    others = [c for c in found if not all(m.startswith("evalapp.sim.") for m in c)]
    assert not others, "circles of files outside the world's:\n" + "\n".join(f"  {c}" for c in others)
    assert len(found) <= 1, f"the world has {len(found)} circles; one is its own: {found[1:]}"
