"""The ``remote`` agent kind: each step the rollout asks an agent server for the action (protocol: ``wire.py``).

One episode is one session on the server; the unit of a remote agent is one episode (run several with
``--workers``). Each request waits ``timeout`` seconds and is tried ``retries`` more times (backing off 0.1, 0.2,
0.4 ... s) when the server cannot be reached, does not answer in time or answers 502-504; then, or at once on any
other error, the episode fails with a message naming the agent, the server, the step and what happened.
"""
from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence
from urllib.parse import urlsplit

from .failures import AgentFailed
from .python_agent import checked_action
from .wire import FRAME_ENCODINGS, PROTOCOL, dumps, encode_observation, encode_reference

if TYPE_CHECKING:
    from .registry import AgentError, AgentSpec
    from .references import References

RETRY_STATUS = (502, 503, 504)  # a proxy or a busy server: worth asking again


def check_remote_settings(out: dict, say: Callable[[str], "AgentError"]) -> None:
    url = out.get("url")
    if not url:
        raise say("a remote agent needs a url: --url http://host:port")
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError:
        port = None
        raise say(f"url {url!r}: the port must be a number") from None
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise say(f"url {url!r} must look like http://host:port")
    out["url"] = f"{parts.scheme}://{parts.hostname}{f':{port}' if port else ''}{parts.path.rstrip('/')}"
    if not 0 < out["timeout"] <= 3600:
        raise say(f"timeout must be between 0 and 3600 seconds, got {out['timeout']}")
    if not 0 <= out["retries"] <= 10:
        raise say(f"retries must be between 0 and 10, got {out['retries']}")
    if out["frame"] not in FRAME_ENCODINGS:
        raise say(f"frame must be one of {', '.join(FRAME_ENCODINGS)}, got {out['frame']!r}")


def _why(e: Exception) -> str:
    text = str(e)
    for marker, said in (("Connection refused", "connection refused"),
                         ("RemoteDisconnected", "the server closed the connection without answering"),
                         ("Connection reset", "the connection was reset"),
                         ("Connection aborted", "the connection was closed mid-answer"),
                         ("Name or service not known", "unknown host")):
        if marker in text:
            return said
    return text[:200]


class RemoteClient:
    """Requests to one agent server, with the per-request timeout and bounded retries."""

    def __init__(self, url: str, timeout: float, retries: int):
        import requests

        self.url, self.timeout, self.retries = url, float(timeout), int(retries)
        self.http = requests.Session()

    def post(self, route: str, body: dict, step: Optional[int] = None, retries: Optional[int] = None) -> dict:
        import requests

        where = f"step {step}: {self.url}" if step is not None else f"{route.strip('/')}: {self.url}"
        data = dumps(body)
        tries = 1 + (self.retries if retries is None else retries)
        whys: list[str] = []  # each try's trouble, in order: "closed mid-answer, then connection refused"
        for attempt in range(tries):
            if attempt:
                time.sleep(min(0.1 * 2 ** (attempt - 1), 2.0))
            try:
                r = self.http.post(self.url + route, data=data, timeout=self.timeout,
                                   headers={"Content-Type": "application/json"})
            except requests.Timeout:
                whys.append(f"no answer within {self.timeout:g} s")
                continue
            except requests.ConnectionError as e:
                whys.append(_why(e))
                continue
            if r.status_code in RETRY_STATUS:
                whys.append(f"HTTP {r.status_code}")
                continue
            try:
                got = r.json()
            except ValueError:
                got = None
            if r.status_code != 200:
                said = got.get("error") if isinstance(got, dict) else r.text[:200]
                raise AgentFailed(f"{where}: the server answered HTTP {r.status_code}: {said}")
            if not isinstance(got, dict):
                raise AgentFailed(f"{where}: the answer is not a JSON object: {r.text[:120]!r}")
            return got
        said = ", then ".join(w for i, w in enumerate(whys) if w not in whys[:i])
        raise AgentFailed(f"{where}: {said} ({tries} tr{'ies' if tries > 1 else 'y'})")

    def close(self) -> None:
        self.http.close()


class RemotePolicy:
    """The rollout's policy for a remote agent: one episode, one session on its server."""

    def __init__(self, spec: AgentSpec, references: Optional[References] = None):
        s = spec.settings
        self.name, self.frame, self.references = spec.name, s["frame"], references
        self.sees = bool(s["reference"])
        self.client = RemoteClient(s["url"], s["timeout"], s["retries"])
        self.session: Optional[str] = None
        self.step = 0

    def reset(self, envs: Sequence, episodes: Sequence) -> None:
        e = episodes[0]  # the kind's batch is 1
        ref = self.references.path(e.task) if self.sees and self.references is not None else None
        got = self.client.post("/reset", {"protocol": PROTOCOL, "task": e.task, "episode": e.episode, "seed": e.seed,
                                          "steps": e.steps, "reference": encode_reference(ref)})
        if not isinstance(got.get("session"), str):
            raise AgentFailed(f"reset: {self.client.url} answered no session: {str(got)[:120]}")
        self.session, self.step = got["session"], 0

    def act(self, observations: Sequence[dict], envs: Sequence, infos: Sequence[dict] = ()) -> list:
        body: dict[str, Any] = {"session": self.session, "step": self.step,
                                "observation": encode_observation(observations[0], self.frame),
                                "info": infos[0] if infos else {}}
        got = self.client.post("/act", body, step=self.step)
        if "action" not in got:
            raise AgentFailed(f"step {self.step}: {self.client.url} answered no action")
        out = [checked_action(self.step, got["action"])]
        self.step += 1
        return out

    def close(self) -> None:
        if self.session is not None:
            try:
                self.client.post("/close", {"session": self.session}, retries=0)
            except AgentFailed:
                pass  # a server that died has nothing left to close
            self.session = None
        self.client.close()
