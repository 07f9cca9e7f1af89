"""The parts of the route fuzz (tests/web/test_web_fuzz.py): the hostile corpus, a recording request class that
says which query, form and file fields a handler reads, the admin pages' own forms and links as valid baselines,
and a snapshot of every table of the real SQLite file to compare against and restore.

Why record reads instead of listing each route's fields by hand: a new route, or a new field of an old one, is
then fuzzed without anyone touching the test. Why restore after every request that changed the database: every
request then meets the same state, so a failure replays alone (and Hypothesis can shrink it).
"""
from __future__ import annotations

import json
import re
import sqlite3
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import quote, urlsplit

from flask import Request
from werkzeug.datastructures import ImmutableMultiDict
from werkzeug.exceptions import HTTPException
from werkzeug.routing import Rule

MAX_ID = 2**63 - 1

# Every string a careless or hostile user has sent, or might: numbers Python's int()/float() take but a database
# cannot hold or a person did not mean, control and bidi characters, paths, mathtext, spreadsheet formulas, markup.
CORPUS: tuple[str, ...] = (
    "", " ", "0", "1", "-1", "+1", "01", "1.5", "1e309", "-1e309", "nan", "inf", "0x10", "1_000",
    "99999999999999999999999", str(MAX_ID), str(MAX_ID + 1), str(2**64), str(-(2**63) - 1),
    "²", "٣", "1²", "١٢٣", "𝟗", "Ⅻ", "０", "٠.٥",
    "\x00", "a\x00b", "\r\n", "line\nbreak", "\x1b[31mred", "\x7f", "\u202e", "abc\u202edef", "\u200f", "\ufeff",
    "\u0301", "😀", "𒐫",
    "/", "../", "../../etc/passwd", "..\\..\\win.ini", "a/b", "%2e%2e%2f", "//", ".", "..", "\\", "?", "#", "&a=b",
    "m$\\bogus{$x", "$", "$$", "\\frac{", "^_{}", "%", "%00", "%ff",
    "=1+1", "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)", "=HYPERLINK(\"http://x\")", "\t=1",
    "<script>alert(1)</script>", "\"><img src=x onerror=alert(1)>", "{{7*7}}", "{% raw %}",
    "' OR 1=1 --", "'; DROP TABLE judgments; --",
    "true", "null", "[]", "{}", "default", "all", "group:nope", "left", "tie", "csv", "ratings", "bias",
    "x" * 4_000, "é" * 3_000, "9" * 5_000, "a" * 100_000,
)

# The few every input of every route gets in the default suite (the slow suite sends all of CORPUS): each stands
# for a class of the findings.
CORE: tuple[str, ...] = ("٣", "²", "٠.٥", "99999999999999999999999", str(MAX_ID + 1), "-1", "", "a\x00b", "abc\u202edef",
                         "../../etc/passwd", "m$\\bogus{$x", "=1+1", "<script>alert(1)</script>", "a" * 100_000)

# JSON values beyond strings (bodies of the JSON routes).
JSON_VALUES: tuple[object, ...] = (
    None, True, False, 0, -1, 1, 1.5, float("inf"), 10**30, -(10**30), MAX_ID, MAX_ID + 1, [], {}, [1, 2],
    {"left": 1, "right": 2}, {"left": "x" * 10_000}, {"a": {"b": {"c": [None]}}}, "left", "right", "tie",
)

# Raw bodies and query strings that no form encoder would write.
RAW_BODIES: tuple[bytes, ...] = (
    b"", b"\x00" * 64, b"\xff\xfe\xfd", b"{", b"[" * 50_000, b'{"assignment": 1e999999}', b"a=%ff&b=%zz&&&=",
    b"NaN", b'{"assignment": NaN, "outcome": "left"}', b'{"__proto__": {}}', "é".encode("latin-1"),
)
RAW_QUERIES: tuple[bytes, ...] = (b"study=%ff%fe", b"study=%00", b"group=%zz", b"&&&=", b"=", b"study", b"a" * 20_000)

OVERSIZED = 3 * 1024 * 1024  # bytes: above the app's MAX_CONTENT_LENGTH




def foreign_digits(value: object) -> bool:
    """Whether a string holds a digit other than 0-9 ("٣", "²", "𝟗"): int() or float() would read some of them as
    a number the user did not type."""
    return isinstance(value, str) and any(ch.isdigit() and not "0" <= ch <= "9" for ch in value)


def stored_verbatim(value: str, rows: list) -> bool:
    """Whether ``value`` is in one of ``rows`` as it was sent (as text, or JSON-escaped)."""
    escaped = json.dumps(value)[1:-1]
    return any(isinstance(c, str) and (value in c or escaped in c) for r in rows for c in r)


# --------------------------------------------------------------------------- which fields a handler reads

_reads: set[tuple[str, str]] = set()


class _RecordingDict(ImmutableMultiDict):
    """An ImmutableMultiDict that notes every key looked up in it, with the kind of field it holds."""

    kind = "args"

    def _note(self, key: object) -> None:
        if isinstance(key, str):
            _reads.add((self.kind, key))

    def __getitem__(self, key):
        self._note(key)
        return super().__getitem__(key)

    def get(self, key, default=None, type=None):
        self._note(key)
        return super().get(key, default=default, type=type)

    def getlist(self, key, type=None):
        self._note(key)
        return super().getlist(key, type=type)

    def __contains__(self, key):
        self._note(key)
        return super().__contains__(key)


class _Args(_RecordingDict):
    kind = "args"


class _Form(_RecordingDict):
    kind = "form"


class _Files(_RecordingDict):
    kind = "files"


class RecordingRequest(Request):
    """Flask's request, with query, form and file fields that record which keys the app looks up."""

    parameter_storage_class = _Args

    def _load_form_data(self) -> None:
        super()._load_form_data()
        d = self.__dict__
        d["form"] = _Form(d["form"])
        d["files"] = _Files(d["files"])


def start_recording() -> None:
    _reads.clear()


def recorded() -> set[tuple[str, str]]:
    """(kind, key) of every field looked up since :func:`start_recording`: kind is args, form or files."""
    return set(_reads)


# --------------------------------------------------------------------------- the pages' own forms and links

@dataclass
class Form:
    action: str
    method: str
    multipart: bool
    fields: list[tuple[str, str]] = field(default_factory=list)  # (name, value) as a browser would send them
    unchecked: list[tuple[str, str]] = field(default_factory=list)  # checkboxes left unticked


class _PageParser(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.forms: list[Form] = []
        self.links: list[str] = []
        self._form: Form | None = None
        self._select: str | None = None
        self._select_value: str | None = None

    def handle_starttag(self, tag: str, attrs: list) -> None:
        a = {k: (v or "") for k, v in attrs}
        for key in ("href", "src", "action"):
            if a.get(key):
                self.links.append(a[key])
        if tag == "form":
            self._form = Form(a.get("action", ""), a.get("method", "get").upper(),
                              a.get("enctype", "") == "multipart/form-data")
            self.forms.append(self._form)
        elif self._form is None or "name" not in a:
            if tag == "option" and self._select is not None and self._select_value is None:
                self._select_value = a.get("value", "")
            return
        elif tag == "input":
            kind = a.get("type", "text")
            if kind in ("checkbox", "radio"):
                target = self._form.fields if "checked" in a else self._form.unchecked
                target.append((a["name"], a.get("value", "on")))
            elif kind != "file":
                self._form.fields.append((a["name"], a.get("value", "")))
        elif tag == "select":
            self._select, self._select_value = a["name"], None
        elif tag == "textarea":
            self._form.fields.append((a["name"], ""))

    def handle_endtag(self, tag: str) -> None:
        if tag == "form":
            self._form = None
        elif tag == "select" and self._select is not None and self._form is not None:
            self._form.fields.append((self._select, self._select_value or ""))
            self._select = None


def parse_page(html: str) -> tuple[list[Form], list[str]]:
    """The forms of a page (as a browser would fill them in unchanged) and every href, src and action on it."""
    p = _PageParser()
    p.feed(html)
    return p.forms, p.links


def match(app, url: str, method: str) -> tuple[str, dict] | None:
    """(endpoint, path arguments) of an app URL, or None for another site or no route."""
    parts = urlsplit(url)
    if parts.netloc and parts.netloc != "localhost":
        return None
    try:
        return app.url_map.bind("localhost").match(parts.path, method)
    except HTTPException:
        return None


_ARGUMENT = re.compile(r"<(?:(\w+)(?:\([^)]*\))?:)?(\w+)>")


def build_path(rule: Rule, values: dict[str, str]) -> str:
    """The rule's path with each argument replaced by a value, percent-encoded as a browser would (a ``path``
    argument keeps its slashes); the value need not fit the converter, so the router itself is fuzzed too."""
    def fill(m: re.Match) -> str:
        return quote(values[m.group(2)], safe="/" if m.group(1) == "path" else "")
    return _ARGUMENT.sub(fill, rule.rule)


# --------------------------------------------------------------------------- the database, every table

class Snapshot:
    """Every table of a SQLite file, taken once; ``changed()`` compares the live file with it, ``restore()``
    writes it back (SQLite's backup API, through the live file's own locks, so the app's engine may stay open).

    Why ``PRAGMA data_version`` first: it moves only when another connection committed, so the full comparison
    runs only after a request that wrote something (most fuzzed requests write nothing)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.copy = sqlite3.connect(":memory:")
        with sqlite3.connect(self.path) as live:
            live.backup(self.copy)
        self.tables = dump(self.copy)
        self.watch = sqlite3.connect(self.path)
        self.version = self._version()

    def _version(self) -> int:
        return self.watch.execute("PRAGMA data_version").fetchone()[0]

    def changed(self) -> dict[str, tuple[int, int, list]]:
        """{table: (rows before, rows now, rows new or changed)} of every table whose rows differ from the
        snapshot."""
        if self._version() == self.version:
            return {}
        now = dump(self.watch)
        diff = {t: (len(self.tables.get(t, [])), len(now.get(t, [])),
                    [r for r in now.get(t, []) if r not in set(self.tables.get(t, []))])
                for t in set(self.tables) | set(now) if self.tables.get(t) != now.get(t)}
        if not diff:
            self.version = self._version()
        return diff

    def restore(self) -> None:
        with sqlite3.connect(self.path) as live:
            self.copy.backup(live)
        self.version = self._version()


def dump(conn: sqlite3.Connection) -> dict[str, list[tuple]]:
    names = [r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
    return {n: conn.execute(f'SELECT * FROM "{n}" ORDER BY rowid').fetchall() for n in names}
