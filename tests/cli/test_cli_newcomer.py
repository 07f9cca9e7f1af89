"""What a newcomer met on the command line: links that point at the running server, one "did you mean" and one
exit code for an unknown name in every command, a rollout of another length warned about, a help example that
works."""
from __future__ import annotations

import json
import os
import re

from click.testing import CliRunner

from evalapp.cli import main
from tests.helpers.server import free_port, start_server, stop_server


def _db(folder):
    from evalapp.store.db import Database

    return Database(os.environ.get("EVALAPP_DATABASE_URL") or f"sqlite:///{folder / 'evalapp.db'}")


def run(*args):
    res = CliRunner().invoke(main, list(args), catch_exceptions=False)
    assert "Traceback" not in res.output
    return res


def test_printed_links_use_the_running_servers_address(tmp_path, monkeypatch, database):
    folder = tmp_path / "inst"
    monkeypatch.setenv("EVALAPP_INSTANCE", str(folder))
    url = database.use(folder)
    assert run("init").exit_code == 0
    res = run("annotator", "add", "alice")
    assert res.exit_code == 0 and "http://127.0.0.1:5000/login/" in res.output
    assert "no running server of this instance found: the link assumes http://127.0.0.1:5000" in res.output
    port = free_port()
    proc = start_server(folder, port, tmp_path / "serve.log", threads=2,
                        database_url=url if url.startswith("postgresql") else None)
    try:
        res = run("annotator", "add", "bob")
        assert res.exit_code == 0 and f"http://127.0.0.1:{port}/login/" in res.output, res.output
        assert "assumes" not in res.output
        assert f"http://127.0.0.1:{port}/login/" in run("annotator", "link", "bob").output
        assert "https://a.example/login/" in run("annotator", "link", "bob", "--url", "https://a.example").output
    finally:
        stop_server(proc)
    # a server that is gone (here killed by SIGTERM, its file left behind) is not taken for a running one
    assert "the link assumes http://127.0.0.1:5000" in run("annotator", "link", "bob").output


def test_unknown_names_get_did_you_mean_and_exit_1_everywhere(tmp_path, monkeypatch, database):
    folder = tmp_path / "inst"
    monkeypatch.setenv("EVALAPP_INSTANCE", str(folder))
    database.use(folder)
    assert run("init").exit_code == 0
    res = run("rollout", "--agents", "grot", "--tasks", "collect_wood", "--episodes", "1", "--steps", "5")
    assert res.exit_code == 1 and "unknown agent 'grot'; did you mean 'GROOT'?" in res.output
    from evalapp.agents.registry import resolve_agents

    resolve_agents(_db(folder), ["GROOT"])  # stored, as on its first rollout
    res = run("videos", "list", "--agent", "grot")
    assert res.exit_code == 1 and "unknown agent 'grot'; did you mean 'GROOT'?" in res.output
    res = run("sim", "record", "--task", "colect_wood", "--out", str(tmp_path / "x.mp4"))
    assert res.exit_code == 1 and "unknown task 'colect_wood'; did you mean 'collect_wood'?" in res.output
    assert "Usage:" not in res.output
    res = run("study", "create", "s", "--agents", "grot,noop")
    assert res.exit_code == 1 and "Did you mean 'GROOT'?" in res.output

    # a rollout whose length differs from the videos it will be paired with is warned about, as the jobs form does
    assert run("rollout", "--agents", "random", "--tasks", "collect_wood", "--episodes", "1", "--steps", "3",
               "--quiet").exit_code == 0
    res = run("rollout", "--agents", "noop", "--tasks", "collect_wood", "--episodes", "1", "--steps", "4", "--quiet")
    assert res.exit_code == 0
    assert ("Warning: steps 4: a rollout step is one frame, and the videos these would be paired with are "
            "collect_wood: 3 frames") in res.output
    assert "a study with equal never pairs them (steps 3 would match)" in res.output


def test_the_study_create_help_example_runs(tmp_path, monkeypatch, database):
    folder = tmp_path / "inst"
    monkeypatch.setenv("EVALAPP_INSTANCE", str(folder))
    database.use(folder)
    assert run("init").exit_code == 0
    help_text = run("study", "create", "--help").output
    example = re.search(r"Example: evalapp (study create .*)", " ".join(help_text.split())).group(1)
    import shlex

    from evalapp.agents.registry import resolve_agents

    args = shlex.split(example)
    agents = args[args.index("--agents") + 1].split(",")
    resolve_agents(_db(folder), agents)  # the built-ins it names become stored agents, as on their first rollout
    res = run(*args)
    assert res.exit_code == 0, res.output
    d = json.loads(run("study", "list", "--format", "json").output)
    assert any(s["name"] == "build-active" and s["agents"] == agents for s in d)
