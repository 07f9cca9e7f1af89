"""The one name rule (evalapp/names.py) where agents are registered: import, rollouts, the agent table."""
from __future__ import annotations

import pytest

from evalapp.errors import InvalidInput
from evalapp.formats.escape import csv_cell, latex_text, markdown_text
from evalapp.names import check_name, name_problem, whole_number
from evalapp.store.catalog import get_or_create_agent, save_agent_settings


@pytest.mark.parametrize("bad,why", [("a/b", "path separator"), ("a\\b", "path separator"), ("..", "path segment"),
                                     (".", "path segment"), ("x\x00", "U+0000"), ("x\ny", "U+000A"),
                                     ("x\ty", "U+0009"), ("x\u202ey", "U+202E"), ("x\u2069", "U+2069"),
                                     ("x\u202a", "U+202A")])
def test_name_problem_says_which_character(bad, why):
    assert why in name_problem(bad)
    with pytest.raises(InvalidInput, match="agent name cannot be"):
        check_name("agent", bad)


@pytest.mark.parametrize("ok", ["VPT(bc)", "STEVE-1(visual)", "a..b", "Zoë 李", "m$x{y}", "=x"])
def test_ordinary_names_pass(ok):
    assert name_problem(ok) is None and check_name("study", ok) == ok


@pytest.mark.parametrize("space", ["\u00a0", "\u2007", "\u202f", "\u3000", "\u2002", "\u1680", "\u205f"])
def test_look_alike_spaces_are_refused(space):
    assert "look-alike space" in name_problem(f"a{space}b")
    with pytest.raises(InvalidInput, match="ordinary space"):
        check_name("annotator", f"a{space}b")


@pytest.mark.parametrize("typed,stored", [("ａｌｉｃｅ", "alice"), ("ﬁle", "file"), ("Ⅻ", "XII"), ("x²", "x2"),
                                          ("e\u0301", "\u00e9")])
def test_names_are_stored_in_nfkc(typed, stored):
    assert check_name("study", typed) == stored


def test_a_full_width_solidus_is_a_path_separator():
    assert "path separator" in name_problem("a\uff0fb")


def test_one_name_whatever_the_unicode_form(db):
    from evalapp.store.annotators import AnnotatorExists, create_annotator

    a, _ = create_annotator(db, "ｂｏｂ")
    assert a.name == "bob"
    with pytest.raises(AnnotatorExists):
        create_annotator(db, "bob")
    with pytest.raises(InvalidInput, match="look-alike"):
        create_annotator(db, "a\u00a0b")
    with db.write() as s:
        first = get_or_create_agent(s, "ＧＲＯＯＴ").id
    with db.write() as s:
        assert get_or_create_agent(s, "GROOT").id == first


def test_agents_with_bad_names_are_not_created(db):
    with pytest.raises(InvalidInput, match="U\\+202E"):
        with db.write() as s:
            get_or_create_agent(s, "GR\u202eOOT")
    with pytest.raises(InvalidInput, match="path separator"):
        save_agent_settings(db, "a/b", "noop", {})
    with db.write() as s:
        assert get_or_create_agent(s, "GROOT").name == "GROOT"


def test_import_rejects_an_agent_folder_with_a_control_character(db, video_dir, tmp_path):
    from evalapp.arena.imports import import_path
    from tests.helpers.arena import make_mp4

    make_mp4(tmp_path / "in" / "bad\u202eagent" / "collect_wood" / "episode_0.mp4", seed=3)
    report = import_path(db, video_dir, tmp_path / "in")
    assert len(report.rejected) == 1 and "U+202E" in str(report.rejected[0])


@pytest.mark.parametrize("raw", ["²", "٣", "１", "-1", "1.0", "", " ", "9" * 20, True, None, 2.0])
def test_whole_number_takes_ascii_digits_only(raw):
    with pytest.raises(InvalidInput):
        whole_number(raw, "n", lo=0, hi=10**6)


def test_whole_number_accepts_plain_numbers():
    assert whole_number(" 42 ", "n") == 42 and whole_number(7, "n", 1, 9) == 7


def test_csv_cell_neutralises_formulas_but_not_numbers():
    for v in ("=1+1", "+x", "-x", "@SUM(A1)", "\tx", "\rx", "-1+1", "=-12.5"):
        assert csv_cell(v) == "'" + v
    for v in (-12.5, 3, "-12.5", "+3", "1e-3", "-.5", "GROOT", "", "a=b"):
        assert csv_cell(v) == v
    assert csv_cell(None) == ""


def test_markdown_and_latex_escape_every_special_character():
    assert markdown_text("<img src=x onerror=a()>|&") == "&lt;img src=x onerror=a()&gt;\\|&amp;"
    assert latex_text("\\{}") == r"\textbackslash{}\{\}"
    assert latex_text("a_b & 50% $x# ~^\n") == r"a\_b \& 50\% \$x\# \textasciitilde{}\textasciicircum{} "
