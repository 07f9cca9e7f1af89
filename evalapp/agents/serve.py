"""``evalapp agent-serve``: any Python agent (``evalapp.agents.protocol``) served by the remote protocol (``wire.py``),
so that a policy can run on its own (GPU) host while the rollout runs elsewhere.

Each ``/reset`` opens a session with an agent object: an idle one from an earlier, closed session (so a model is
loaded once), or a new ``factory(**options)``; ``/close`` gives it back. Sessions not heard from for
``SESSION_IDLE_S`` are dropped. What the agent raises is answered with HTTP 500 and its message (the rollout fails
that episode); a malformed request with 400, an unknown session with 404.
"""
from __future__ import annotations

import secrets
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Optional

from flask import Flask, Response, request

from .failures import AgentFailed
from .python_agent import load_entry, make_agent
from .wire import PROTOCOL, WireError, decode_observation, decode_reference, dumps

SESSION_IDLE_S = 600.0
MAX_SESSIONS = 64


@dataclass
class _Session:
    agent: Any
    seen: float = field(default_factory=time.monotonic)
    last: Optional[tuple[int, bytes]] = None  # (step, answer): a retried step gets the same action
    lock: threading.Lock = field(default_factory=threading.Lock)


def _answer(body: dict, status: int = 200) -> Response:
    return Response(dumps(body), status=status, mimetype="application/json")


def create_agent_app(entry: str, options: Optional[dict] = None, path: Optional[str] = None) -> Flask:
    """The agent server's WSGI app. The entry is imported now: a bad one is an AgentFailed before serving."""
    options = dict(options or {})
    load_entry(entry, path)
    app = Flask(__name__)
    sessions: dict[str, _Session] = {}
    idle: list[Any] = []
    guard = threading.Lock()

    def body() -> dict:
        got = request.get_json(silent=True)
        if not isinstance(got, dict):
            raise WireError("the request body must be a JSON object")
        return got

    def session_of(got: dict) -> _Session:
        s = sessions.get(str(got.get("session")))
        if s is None:
            raise LookupError(f"no session {got.get('session')!r} (closed, expired after {SESSION_IDLE_S:g} s idle, "
                              "or the server restarted)")
        s.seen = time.monotonic()
        return s

    @app.errorhandler(WireError)
    def bad_request(e: WireError) -> Response:
        return _answer({"error": str(e)}, 400)

    @app.errorhandler(LookupError)
    def no_session(e: LookupError) -> Response:
        return _answer({"error": str(e.args[0])}, 404)

    @app.errorhandler(AgentFailed)
    def agent_failed(e: AgentFailed) -> Response:
        return _answer({"error": str(e)}, 500)

    @app.get("/")
    def hello() -> Response:
        return _answer({"protocol": PROTOCOL, "entry": entry, "sessions": len(sessions)})

    @app.post("/reset")
    def reset() -> Response:
        got = body()
        if got.get("protocol", PROTOCOL) != PROTOCOL:
            raise WireError(f"this server speaks {PROTOCOL}, the request {got.get('protocol')!r}")
        if not isinstance(got.get("task"), str):
            raise WireError("reset needs the task id (a string)")
        reference = decode_reference(got.get("reference"))
        with guard:
            now = time.monotonic()
            for sid in [k for k, s in sessions.items() if now - s.seen > SESSION_IDLE_S]:
                idle.append(sessions.pop(sid).agent)
            if len(sessions) >= MAX_SESSIONS:
                return _answer({"error": f"{MAX_SESSIONS} sessions open; close some"}, 503)
            agent = idle.pop() if idle else None
        if agent is None:
            agent = make_agent(entry, options, path)
        try:
            agent.reset(got["task"], reference)
        except Exception as e:  # noqa: BLE001 - the agent's own code: answered, not crashed on
            raise AgentFailed(f"reset() raised {type(e).__name__}: {e}") from None
        sid = secrets.token_hex(8)
        with guard:
            sessions[sid] = _Session(agent)
        return _answer({"session": sid})

    @app.post("/act")
    def act() -> Response:
        got = body()
        s = session_of(got)
        step = got.get("step")
        if not isinstance(step, int):
            raise WireError("act needs the step (a whole number)")
        with s.lock:
            if s.last is not None and s.last[0] == step:
                return Response(s.last[1], mimetype="application/json")
            obs = decode_observation(got.get("observation"))
            try:
                action = s.agent.act(obs)
            except Exception as e:  # noqa: BLE001 - the agent's own code
                raise AgentFailed(f"step {step}: act() raised {type(e).__name__}: {e}") from None
            try:
                answer = dumps({"action": action})
            except (TypeError, ValueError) as e:
                raise AgentFailed(f"step {step}: the action is not JSON: {e}") from None
            s.last = (step, answer)
        return Response(answer, mimetype="application/json")

    @app.post("/close")
    def close() -> Response:
        got = body()
        with guard:
            s = sessions.pop(str(got.get("session")), None)
            if s is not None:
                idle.append(s.agent)
        return _answer({})

    return app


def serve(entry: str, port: int, host: str = "127.0.0.1", options: Optional[dict] = None, path: Optional[str] = None,
          threads: int = 4, ready: Any = print) -> None:
    """Serve the agent until interrupted (waitress, ``threads`` requests at once)."""
    import waitress

    app = create_agent_app(entry, options, path)
    ready(f"agent-serve: {entry} on http://{host}:{port} ({PROTOCOL}; docs/rollout.md \"Remote agents\")")
    waitress.serve(app, host=host, port=port, threads=threads, ident="evalapp-agent-serve", _quiet=True)
