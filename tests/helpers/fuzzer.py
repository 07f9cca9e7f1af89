"""The route fuzzer of tests/web/test_web_fuzz.py: a populated instance, its three kinds of caller, and a
``send`` that fails on any 5xx and on any 4xx that changed the database.

What it knows of the app it learns from the app: the routes from ``app.url_map``, valid path arguments and form
bodies from the pages' own links and forms (crawled as the admin, signed in through a real sign-in link, each
request with its caller's CSRF token), and which fields a handler reads by recording its lookups
(:class:`tests.helpers.fuzz.RecordingRequest`) on that valid request.
"""
from __future__ import annotations

import io
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from werkzeug.datastructures import MultiDict
from werkzeug.routing import Rule

from evalapp.arena.cache import forget
from tests.helpers import fuzz
from tests.helpers.arena import CSRF_META, make_mp4, signed_in

ROLES = ("admin", "annotator", "signed_out")
AUTH = ("header", "Authorization")  # an input beside the fields: a hostile Bearer header
CSRF = object()  # in a baseline form: the CSRF token of the role that sends it
_BIG = b"x=" + b"a" * fuzz.OVERSIZED


@dataclass(frozen=True)
class Target:
    rule: Rule
    method: str

    @property
    def name(self) -> str:
        return f"{self.method} {self.rule.rule}"


@dataclass(frozen=True)
class Baseline:
    """One valid request for a route: path arguments, form (name, value) pairs, files, or a JSON body."""

    path_args: dict
    form: tuple = ()
    files: tuple = ()  # (name, filename, bytes)
    json: object = None


@dataclass
class Probe:
    """What one fuzzed request changes in its baseline (None: the baseline's)."""

    what: str
    args: dict | None = None
    query: list | bytes | None = None
    form: list | None = None
    files: tuple | None = None
    body: bytes | None = None
    content_type: str | None = None
    json: object = None
    headers: dict | None = None
    expect: int | None = None
    number: str | None = None  # a value with digits other than 0-9: if the request writes, it must store it as sent


@dataclass
class Fuzzer:
    app: object
    clients: dict
    csrf: dict
    upload: bytes
    snapshot: fuzz.Snapshot | None = None
    known: dict = field(default_factory=dict)  # endpoint -> [path argument dicts seen on pages]
    forms: dict = field(default_factory=dict)  # endpoint -> [Form]
    json_bodies: dict = field(default_factory=dict)  # endpoint -> a valid JSON body
    failures: dict = field(default_factory=dict)  # (route, role, input, problem) -> [messages]
    sent: int = 0
    last: object = None  # the last response
    cookies: dict = field(default_factory=dict)  # role -> its session cookie, put back after every request

    # ------------------------------------------------------------------ what there is to fuzz
    def targets(self) -> list[Target]:
        return [Target(rule, method) for rule in sorted(self.app.url_map.iter_rules(), key=lambda r: r.rule)
                for method in sorted(rule.methods)]

    def baselines(self, target: Target) -> list[Baseline]:
        """Up to three valid requests: the route's path arguments seen on pages (else a plain value), and for a
        POST each differently-shaped form of the pages that posts to it, or its JSON body."""
        endpoint = target.rule.endpoint
        seen_args = [{k: str(v) for k, v in a.items()} for a in self.known.get(endpoint, [])[:1]]
        plain = {a: ("1" if type(c).__name__ == "IdConverter" else "x") for a, c in target.rule._converters.items()}
        args_sets = seen_args or [plain]
        if target.method != "POST":
            return [Baseline(a) for a in args_sets]
        shapes, out = set(), []
        for f in self.forms.get(endpoint, []):
            shape = frozenset(n for n, _ in f.fields)
            if shape not in shapes:
                shapes.add(shape)
                files = (("file", "reference.mp4", self.upload),) if f.multipart else ()
                out.append(Baseline(_action_args(self.app, f, endpoint, args_sets[0]), tuple(_filled(f)), files))
        if endpoint in self.json_bodies:
            out.append(Baseline(args_sets[0], json=self.json_bodies[endpoint]))
        return out[:3] or [Baseline(args_sets[0])]

    def inputs(self, role: str, target: Target, base: Baseline) -> list[tuple[str, str]]:
        """(kind, name) of every input of the route: its path arguments, the fields its handler looked up on the
        baseline request (recorded), the JSON body's keys and the Authorization header. HEAD and OPTIONS get
        their path arguments only: HEAD runs GET's handler, whose inputs are fuzzed through GET."""
        fuzz.start_recording()
        self.send(role, target, base, Probe("baseline"))
        path = [("path", a) for a in base.path_args]
        if target.method in ("HEAD", "OPTIONS"):
            return path
        keys = [("json", k) for k in base.json] if base.json is not None else []
        return path + sorted(fuzz.recorded()) + keys + [AUTH]

    # ------------------------------------------------------------------ requests
    def hostile(self, kind: str, name: str, value: str, base: Baseline) -> Probe | None:
        """The baseline with one input replaced by ``value`` (None where HTTP cannot carry it)."""
        probe = self._hostile(kind, name, value, base)
        if probe is not None and fuzz.foreign_digits(value) and _is_number(_value_of(base, kind, name)):
            probe.number = value  # a field the page fills with a number (ASCII digits) was sent other digits
        return probe

    def _hostile(self, kind: str, name: str, value: str, base: Baseline) -> Probe | None:
        what = f"{kind}:{name}={value[:40]!r}"
        if kind == "path":
            return Probe(what, args={name: value})
        if kind == "args":
            return Probe(what, query=[(name, value)])
        if kind == "form":
            return Probe(what, form=_replace(base.form, name, value))
        if kind == "files":
            return Probe(what, files=((name, value[:200] or "f", value.encode("utf-8", "replace")),))
        if kind == "json":
            return Probe(what, json={**base.json, name: value})
        if kind == "header" and not {"\r", "\n"} & set(value):  # a header cannot carry a line break
            # as a WSGI server hands a header over: its bytes read as latin-1
            return Probe(what, headers={name: f"Bearer {value}".encode().decode("latin-1")})
        return None

    def extras(self, target: Target, base: Baseline, full: bool) -> list[Probe]:
        """Query strings and bodies no form would send, and an oversized body (a 413 before anything parses it,
        except from an admin on a view that takes uploads)."""
        out = [Probe(f"query {q[:30]!r}", query=q) for q in (fuzz.RAW_QUERIES if full else fuzz.RAW_QUERIES[:2])]
        if target.method != "POST":
            return out
        types = ("application/x-www-form-urlencoded", "application/json", "multipart/form-data; boundary=x")
        for raw in fuzz.RAW_BODIES if full else fuzz.RAW_BODIES[1:4]:
            out += [Probe(f"body {raw[:30]!r} as {t}", body=raw, content_type=t) for t in types]
        if base.json is not None:
            out += [Probe(f"json {k}={v!r:.40}", json={**base.json, k: v}) for k in base.json
                    for v in (fuzz.JSON_VALUES if full else fuzz.JSON_VALUES[::3])]
        out.append(Probe("oversized form body", body=_BIG, expect=413))
        out.append(Probe("oversized JSON body", body=_BIG, content_type="application/json", expect=413))
        return out

    def send(self, role: str, target: Target, base: Baseline, req: Probe) -> int:
        """Send ``req`` as ``role``; note a 5xx, an unexpected status, or a 4xx that changed the database; put the
        database back as it was whenever the request changed it (so every request meets the same state)."""
        path = fuzz.build_path(target.rule, {**base.path_args, **(req.args or {})})
        headers = dict(req.headers or {})
        kw: dict = {"headers": headers}
        if isinstance(req.query, bytes):
            kw["query_string"] = req.query.decode("latin-1")
        elif req.query is not None:
            kw["query_string"] = req.query
        body_json = req.json if req.json is not None else base.json if req.body is None else None
        if target.method == "POST":
            # a script's way (form posts carry csrf_token too): a POST no page shows a form for still reaches its
            # handler, whose inputs are what is fuzzed
            headers.setdefault("X-CSRFToken", self.csrf[role])
        if req.body is not None:
            kw["data"], kw["content_type"] = req.body, req.content_type or "application/x-www-form-urlencoded"
        elif body_json is not None:
            kw["data"], kw["content_type"] = json.dumps(body_json).encode(), "application/json"
        elif target.method == "POST":
            form = base.form if req.form is None else req.form
            data = MultiDict([(n, self.csrf[role] if v is CSRF else v) for n, v in form])
            for n, fname, content in base.files if req.files is None else req.files:
                data.add(n, (io.BytesIO(content), fname))
            kw["data"] = data
        client = self.clients[role]
        r = self.last = client.open(path, method=target.method, **kw)
        client.set_cookie("session", self.cookies[role])  # signed in as before (/login and /logout change it)
        self.sent += 1
        status = r.status_code
        expect = req.expect
        if expect == 413 and role == "admin" and getattr(self.app.view_functions[target.rule.endpoint],
                                                         "upload_limit", False):
            expect = None
        where = (target.name, role, req.what.split("=")[0])
        label = f"{role} {target.method} {path[:100]!r} {req.what}"
        if status >= 500:
            self._fail(where + ("5xx",), f"{label} -> {status}: {r.get_data(as_text=True)[:300]!r}")
        elif expect is not None and status != expect:
            self._fail(where + ("status",), f"{label} -> {status}, expected {expect}")
        changed = self.snapshot.changed()
        if changed:
            counts = {t: c[:2] for t, c in changed.items()}
            if 400 <= status < 500:
                self._fail(where + ("4xx wrote",), f"{label} -> {status} but changed the database: {counts}")
            elif req.number is not None and not fuzz.stored_verbatim(req.number, [r for c in changed.values()
                                                                               for r in c[2]]):
                self._fail(where + ("took digits",), f"{label} -> {status}: stored something other than the "
                                                     f"{req.number!r} it was sent: {counts}")
            self.snapshot.restore()
            forget(self.app.extensions["evalapp.db"])  # what the process remembers of it, as a restart would
        return status

    def _fail(self, key: tuple, message: str) -> None:
        self.failures.setdefault(key, []).append(message)

    def report(self) -> str:
        lines = [f"{len(self.failures)} kinds of failure in {self.sent} requests:"]
        for msgs in list(self.failures.values())[:40]:
            lines.append(f"  {msgs[0]}" + (f"  (and {len(msgs) - 1} more like it)" if len(msgs) > 1 else ""))
        return "\n".join(lines)

    # ------------------------------------------------------------------ the sweep
    def sweep(self, corpus: tuple[str, ...], full: bool) -> None:
        """Every route, method and role: each input in turn replaced by each value of ``corpus`` (``full``) or
        by every other one, alternating from input to input (so a route with two inputs or more meets them all),
        then the extras."""
        k = 0
        for target in self.targets():
            for role in ROLES:
                for base in self.baselines(target):
                    for kind, name in self.inputs(role, target, base):
                        k += 1
                        for value in corpus if full else corpus[k % 2::2]:
                            req = self.hostile(kind, name, value, base)
                            if req is not None:
                                self.send(role, target, base, req)
                    for req in self.extras(target, base, full):
                        self.send(role, target, base, req)


def _action_args(app: object, form: fuzz.Form, endpoint: str, default: dict) -> dict:
    """The path arguments of a form's own action (a page's form names its row: /admin/annotators/3/exclude)."""
    m = fuzz.match(app, form.action, "POST")
    return {k: str(v) for k, v in m[1].items()} if m and m[0] == endpoint else default


def _filled(form: fuzz.Form) -> list[tuple[str, object]]:
    """A form as a careful user sends it: the page's values, an empty box given a plain value ("fuzz" for a
    name, else 1, 2, ...: two video ids differ), and the first box of a checkbox group none of whose boxes is
    ticked (a job needs an agent)."""
    count = iter(range(1, 1000))
    pairs = [(n, CSRF if n == "csrf_token" else v or ("fuzz" if n == "name" else str(next(count))))
             for n, v in form.fields]
    names = {n for n, _ in pairs}
    for n, v in form.unchecked:
        if n not in names:
            pairs.append((n, v))
            names.add(n)
    return pairs


def _value_of(base: Baseline, kind: str, name: str) -> object:
    if kind == "form":
        return next((v for n, v in base.form if n == name), None)
    return base.json.get(name) if kind == "json" else None


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float, str)) and not isinstance(value, bool) and \
        re.fullmatch(r"[0-9]+(\.[0-9]+)?", str(value)) is not None


def _replace(pairs: tuple, name: str, value: str) -> list:
    out = [(n, value if n == name else v) for n, v in pairs]
    return out if any(n == name for n, _ in pairs) else out + [(name, value)]


# --------------------------------------------------------------------------- the world it runs against

def build(arena: object, tmp: Path) -> Fuzzer:
    """A populated instance (3 agents x 2 tasks of real videos, judgments, a second study, a queued job, an
    uploaded reference video, an agent and an annotator stored before the name rule with mathtext, a formula and
    a bidi control in their names, an open assignment), an admin and an annotator signed in through their
    sign-in links, a signed-out visitor with a CSRF token, and the snapshot every request is compared with."""
    from evalapp.rollout.jobs import create_job
    from evalapp.store.models import Agent, Annotator
    from tests.helpers.rows import rename
    from tests.helpers.arena import judge_some

    app = arena.app
    app.request_class = fuzz.RecordingRequest
    # /play episodes last as long as the task's videos (1.5 s here) unless PLAY_STEPS says otherwise: one started by
    # a probe would then end and store its video in the background during a later request, which would read as that
    # request's write. At 600 steps an episode nobody polls pauses (PLAY_PAUSE_S) long before it ends.
    app.config["PLAY_STEPS"] = 600
    judge_some(arena, 6)
    rename(arena.db, Agent, "GROOT", r"m$\bogus{$x")
    rename(arena.db, Annotator, "judge", "=cmd|\u202e")
    _, admin_token = arena.annotator("boss", is_admin=True)
    _, ann_token = arena.annotator("ann")
    admin, ann = signed_in(app, admin_token), signed_in(app, ann_token)
    anon = app.test_client()
    anon_csrf = CSRF_META.search(anon.get("/").get_data(as_text=True)).group(1)
    assert admin.post("/admin/studies", data={"csrf_token": admin.csrf, "name": "second"}).status_code == 302
    create_job(arena.db, {"agents": "noop", "tasks": "collect_wood", "episodes": "1", "steps": "30"})  # their length
    upload = make_mp4(tmp / "ref.mp4", seed=7, seconds=0.5).read_bytes()
    assert admin.post("/admin/references/collect_wood", data={"csrf_token": admin.csrf, "file": (
        io.BytesIO(upload), "ref.mp4")}, content_type="multipart/form-data").status_code == 303
    pair = ann.get("/api/next").get_json()
    assert pair["assignment"], pair

    fz = Fuzzer(app, {"admin": admin, "annotator": ann, "signed_out": anon},
                {"admin": admin.csrf, "annotator": ann.csrf, "signed_out": anon_csrf}, upload)
    fz.cookies = {role: c.get_cookie("session").value for role, c in fz.clients.items()}
    fz.json_bodies["judge.api_judgments"] = {"assignment": pair["assignment"], "outcome": "left"}
    # /play's script posts JSON with its CSRF header; no page form shows these bodies to the crawler
    fz.json_bodies["play.start"] = {"task": "collect_wood", "episode": 0}
    for endpoint in ("play.post_input", "play.finish", "play.discard", "play.resume"):
        fz.json_bodies[endpoint] = {"tab": "fuzz"}
    _crawl(fz, admin, extra=[f"/login/{ann_token}", pair["left"]["url"], pair["right"]["url"]])
    fz.snapshot = fuzz.Snapshot(Path(app.config["DATABASE_URL"].removeprefix("sqlite:///")))
    return fz


_NOT_PAGES = (".png", ".mp4", ".csv", ".json", ".jsonl", ".md", ".tex", ".markdown", ".latex", ".css", ".js")


def _crawl(fz: Fuzzer, client: object, extra: list[str]) -> None:
    """Every page reachable from the app's argument-free GET routes, two links deep: their links give valid path
    arguments, their forms valid bodies."""
    start = [r.rule for r in fz.app.url_map.iter_rules() if "GET" in r.methods and not r.arguments]
    queue, seen = [(u, 0) for u in start + extra], set()
    while queue:
        url, depth = queue.pop(0)
        if url in seen:
            continue
        seen.add(url)
        m = fuzz.match(fz.app, url, "GET")
        if m is None:
            continue
        _note_args(fz, *m)
        if url.startswith(("/login/", "/v/")) or url.endswith(_NOT_PAGES):
            continue
        r = client.get(url)
        if r.status_code != 200 or r.mimetype != "text/html":
            continue
        forms, links = fuzz.parse_page(r.get_data(as_text=True))
        for f in forms:
            fm = fuzz.match(fz.app, f.action, "POST") if f.method == "POST" else None
            if fm is not None:
                fz.forms.setdefault(fm[0], []).append(f)
                _note_args(fz, *fm)
        if depth < 2:
            queue += [(link, depth + 1) for link in links if link.startswith("/") and not link.startswith("//")]


def _note_args(fz: Fuzzer, endpoint: str, args: dict) -> None:
    args = {k: str(v) for k, v in args.items()}
    if args and args not in fz.known.setdefault(endpoint, []):
        fz.known[endpoint].append(args)
