"""`evalapp videos list` shows each video's world seed, episode and programmatic outcome: real rollouts in the
embedded world and a real imported file on one instance, listed through click's runner."""
from __future__ import annotations

import json
import re
from pathlib import Path

from tests.helpers.rollout import SIZE, evalapp, rollout_rows
from tests.helpers.videos import h264_with_metadata

DOCS = Path(__file__).resolve().parents[2] / "docs" / "app-data.md"
STEPS = 40


def documented_keys() -> list[str]:
    """The keys of the `videos list --format json` table in docs/app-data.md, in order."""
    text = DOCS.read_text()
    section = text[text.index("### What `videos list` shows"):]
    section = section[:section.index("\n### ", 1)]
    return re.findall(r"^\| `(\w+)` \|", section, flags=re.M)


def listed(folder: Path, *args: str) -> list[dict]:
    r = evalapp(folder, "videos", "list", "--format", "json", *args)
    assert r.exit_code == 0, r.output
    return json.loads(r.output)


def test_rollouts_show_seed_episode_level_and_success_imports_show_none(make_instance, tmp_path):
    from evalapp.agents.seeds import world_seed

    inst = make_instance()
    r = evalapp(inst.folder, "rollout", "--agents", "scripted,noop", "--tasks", "collect_dirt", "--episodes", "2",
                "--steps", str(STEPS), "--size", SIZE, "--quiet")
    assert r.exit_code == 0 and "made 4 videos" in r.output, r.output
    clip = h264_with_metadata(tmp_path / "VPT(bc)" / "collect_dirt" / "episode_3.mp4", "VPT(bc)", seed=4)
    assert evalapp(inst.folder, "import", str(tmp_path)).exit_code == 0

    rows = listed(inst.folder)
    assert all(list(v) == documented_keys() for v in rows), "the JSON keys are the ones docs/app-data.md lists"
    stored = {v["id"]: v for v in rollout_rows(inst.db)}  # what the rollout wrote, read back with SQL
    by_agent: dict[str, list[dict]] = {}
    for v in rows:
        by_agent.setdefault(v["agent"], []).append(v)
    assert sorted(by_agent) == ["VPT(bc)", "noop", "scripted"]
    for agent in ("scripted", "noop"):
        got = sorted(by_agent[agent], key=lambda v: v["episode"])
        assert [(v["origin"], v["episode"], v["seed"]) for v in got] == [
            ("rollout", k, world_seed(0, "collect_dirt", k)) for k in (0, 1)]  # the same worlds for both agents
        for v in got:
            s = stored[v["id"]]
            assert (v["level"], v["success"], v["frames"]) == (s["level"], s["success"], STEPS)
            assert v["max_level"] == 3 and isinstance(v["success"], bool)
    scripted = [v["level"] for v in by_agent["scripted"]]
    noop = [v["level"] for v in by_agent["noop"]]
    assert min(scripted) > max(noop), (scripted, noop)  # the columns tell the expert from standing still
    from evalapp.tasks import get_task
    rubric = get_task("collect_dirt").rubric
    assert all(v["level_name"] == rubric[v["level"]] for v in by_agent["scripted"] + by_agent["noop"])
    (imported,) = by_agent["VPT(bc)"]
    assert imported["origin"] == "import" and imported["episode"] == 3 and imported["max_level"] == 3
    assert (imported["seed"], imported["level"], imported["level_name"], imported["success"]) == (None,) * 4
    assert imported["original_name"].endswith(clip.name)

    table = evalapp(inst.folder, "videos", "list", "--task", "collect_dirt").output.splitlines()
    head = table[0].split()
    assert head[:8] == ["id", "agent", "task", "origin", "seed", "episode", "level", "success"]
    cells = {int(line.split()[0]): dict(zip(head, line.split())) for line in table[2:]}
    for v in rows:
        c = cells[v["id"]]
        if v["origin"] == "import":
            assert (c["seed"], c["level"], c["success"]) == ("-", "-", "-")
        else:
            assert (c["seed"], c["episode"]) == (str(v["seed"]), str(v["episode"]))
            assert c["level"] == f"{v['level']}/3" and c["success"] == ("yes" if v["success"] else "no")

    assert [v["agent"] for v in listed(inst.folder, "--agent", "noop")] == ["noop", "noop"]
    assert listed(inst.folder, "--task", "collect_wood") == []  # a known task without videos: none, no error


def test_an_unknown_agent_or_task_filter_is_an_error_with_a_suggestion(make_instance, tmp_path):
    inst = make_instance()
    h264_with_metadata(tmp_path / "GROOT" / "collect_wood" / "a.mp4", "GROOT")
    assert evalapp(inst.folder, "import", str(tmp_path)).exit_code == 0
    for args, message in ((["--agent", "GROTO"], "unknown agent 'GROTO'; did you mean 'GROOT'?"),
                          (["--task", "colect_wood"], "unknown task 'colect_wood'; did you mean 'collect_wood'?")):
        r = evalapp(inst.folder, "videos", "list", *args)
        assert r.exit_code == 1 and f"Error: {message}" in r.output and "Traceback" not in r.output
    (v,) = listed(inst.folder, "--agent", "GROOT")
    assert (v["seed"], v["episode"], v["level"], v["success"]) == (None, None, None, None)
