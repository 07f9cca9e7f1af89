"""`/admin/videos`: each stored video with its world seed, episode, programmatic level and success (a dash where
nothing recorded them), filters with a "did you mean", pages; the same rows as `evalapp videos list`."""
from __future__ import annotations

import json
import re
from html import unescape

from tests.helpers.arena import signed_in
from tests.helpers.rollout import SIZE, evalapp
from tests.helpers.videos import h264_with_metadata

ROW = re.compile(r'<tr data-video="(\d+)">(.*?)</tr>', re.S)


def cells(html: str) -> dict[int, dict[str, str]]:
    """{video id: {column class: text}} of the page's video table (the seed, episode, level and success cells)."""
    out = {}
    for vid, row in ROW.findall(html):
        found = dict(re.findall(r'<td class="(?:text )?(seed|episode|level|success)"[^>]*>(.*?)</td>', row, re.S))
        out[int(vid)] = {k: unescape(re.sub(r"<[^>]+>", "", v)).strip() for k, v in found.items()}
    return out


def admin(app):
    from evalapp.store.annotators import create_annotator

    _, token = create_annotator(app.extensions["evalapp.db"], "boss", is_admin=True)
    return signed_in(app, token)


def test_the_page_shows_what_the_rollouts_recorded_and_dashes_for_an_import(make_instance, tmp_path):
    inst = make_instance(web=True)
    r = evalapp(inst.folder, "rollout", "--agents", "scripted,noop", "--tasks", "collect_dirt", "--episodes", "1",
                "--steps", "40", "--size", SIZE, "--quiet")
    assert r.exit_code == 0, r.output
    h264_with_metadata(tmp_path / "VPT(bc)" / "collect_dirt" / "run.mp4", "VPT(bc)")
    assert evalapp(inst.folder, "import", str(tmp_path)).exit_code == 0
    listed = json.loads(evalapp(inst.folder, "videos", "list", "--format", "json").output)

    c = admin(inst.app)
    page = c.get("/admin/videos")
    assert page.status_code == 200
    html = page.get_data(as_text=True)
    shown = cells(html)
    assert sorted(shown) == sorted(v["id"] for v in listed)
    for v in listed:
        got = shown[v["id"]]
        if v["origin"] == "import":
            assert got == {"seed": "–", "episode": "–", "level": "–", "success": "–"}
        else:
            assert (got["seed"], got["episode"]) == (str(v["seed"]), "0")
            assert got["level"] == f"{v['level']}/3 {v['level_name']}"
            assert got["success"] == ("yes" if v["success"] else "no")
    levels = {v["agent"]: v["level"] for v in listed}
    assert levels["scripted"] > levels["noop"] and levels["VPT(bc)"] is None

    only = cells(c.get("/admin/videos?agent=noop").get_data(as_text=True))
    assert list(only) == [v["id"] for v in listed if v["agent"] == "noop"]
    assert "3 videos" in html and 'href="/admin/videos"' in c.get("/admin").get_data(as_text=True)


def test_pages_filters_and_bad_input(make_instance, tmp_path):
    inst = make_instance(web=True, VIDEOS_PER_PAGE=2)
    for i in range(5):
        h264_with_metadata(tmp_path / "GROOT" / "collect_wood" / f"episode_{i}.mp4", "GROOT", seed=i)
    assert evalapp(inst.folder, "import", str(tmp_path)).exit_code == 0
    c = admin(inst.app)
    seen = []
    for n in (1, 2, 3):
        html = c.get(f"/admin/videos?agent=GROOT&page={n}").get_data(as_text=True)
        assert f"page {n} of 3" in html
        seen += list(cells(html))
        assert ("next ›" in html) == (n < 3) and ("‹ previous" in html) == (n > 1)
    assert len(seen) == len(set(seen)) == 5
    past = c.get("/admin/videos?page=9")
    assert past.status_code == 200 and "No videos on this page" in past.get_data(as_text=True)

    r = c.get("/admin/videos?agent=GROTO")
    assert r.status_code == 404 and "did you mean &#39;GROOT&#39;" in r.get_data(as_text=True)
    r = c.get("/admin/videos?task=colect_wood")
    assert r.status_code == 404 and "collect_wood" in r.get_data(as_text=True)
    assert c.get("/admin/videos?page=abc").status_code == 400
    assert c.get("/admin/videos?page=0").status_code == 400
    assert c.get("/admin/videos?agent=" + "x" * 200).status_code == 400

    from evalapp.store.annotators import create_annotator

    _, token = create_annotator(inst.db, "alice")
    assert signed_in(inst.app, token).get("/admin/videos").status_code == 403
