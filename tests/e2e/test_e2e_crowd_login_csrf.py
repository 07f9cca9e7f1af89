"""Login CSRF through a crowd link, in headless Chromium: a browser signed in as an admin that opens a study link
(from an email, or a form on another site posting it) keeps its admin session until the person there chooses to
switch; choosing does switch."""
from __future__ import annotations

import pytest
from sqlalchemy import func, select

from evalapp.arena.studies import create_study
from evalapp.store.models import Participant
from tests.helpers.browser import chromium, served_arena, serving, signed_in_page

pytestmark = pytest.mark.browser

IDS = "PROLIFIC_PID=P1&STUDY_ID=PSTUDY&SESSION_ID=S1"


def participants(arena) -> int:
    with arena.db.session() as s:
        return s.scalar(select(func.count(Participant.id)))


def is_admin_page(page, base) -> bool:
    return page.goto(f"{base}/admin").status == 200


def test_a_crowd_link_asks_before_it_signs_an_admin_out(app, tmp_path):
    from flask import Flask

    with served_arena(app, tmp_path / "incoming", per=2, seconds=1.5) as (arena, base):
        create_study(arena.db, "crowd", public=True, quota=2)
        _, token = arena.annotator("boss", is_admin=True)
        attacker = Flask("attacker")  # another origin: a page that posts the study link's form on load

        @attacker.get("/")
        def lure():
            fields = "".join(f'<input name="{k}" value="{v}">' for k, v in (x.split("=") for x in IDS.split("&")))
            return (f'<form id="f" method="post" action="{base}/s/crowd">{fields}</form>'
                    '<script>document.getElementById("f").submit()</script>')

        with chromium() as browser, serving(attacker) as evil:
            page = signed_in_page(browser, base, token)
            assert is_admin_page(page, base)

            page.goto(f"{base}/s/crowd?{IDS}")  # the link in an email
            assert page.locator("#switch").is_visible() and page.locator("#signed-in-as").inner_text() == "boss"
            assert participants(arena) == 0 and is_admin_page(page, base)

            page.goto(evil)  # a cross-site form posting the switch: refused, the admin still signed in
            page.wait_for_load_state()
            assert f"{base}/s/crowd" in page.url and "CSRF" in page.content()
            assert participants(arena) == 0 and is_admin_page(page, base)

            page.goto(f"{base}/s/crowd?{IDS}")  # the person chooses to switch
            page.click("#switch-continue")
            page.wait_for_selector("#instructions")
            assert participants(arena) == 1
            assert page.goto(f"{base}/admin").status == 403  # now the participant, not the admin
            page.goto(f"{base}/s/crowd?{IDS}")  # their own link again: no question asked
            assert page.locator("#instructions").is_visible() and not page.locator("#switch").count()
