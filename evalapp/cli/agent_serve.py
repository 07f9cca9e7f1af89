"""``evalapp agent-serve``: serve a Python agent by the remote agent protocol (evalapp/agents/serve.py)."""
from __future__ import annotations

from pathlib import Path

import click

from ..agents.failures import AgentFailed
from .params import KeyValue, WholeNumber


@click.command("agent-serve", epilog="Example: evalapp agent-serve mypkg.agent:make --port 8765 --option hidden=64 "
                                     "(then, where the rollout runs: evalapp agents add mine --kind remote "
                                     "--url http://THIS_HOST:8765)")
@click.argument("entry")
@click.option("--port", default=8765, show_default=True, type=WholeNumber(1, 65535), help="Port to listen on.")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on (0.0.0.0: every interface; the protocol has no authentication, so only "
                   "on a network you trust).")
@click.option("--option", "options", multiple=True, type=KeyValue(),
              help="A keyword argument of the factory, KEY=VALUE (a TOML value). Repeatable.")
@click.option("--app-dir", type=click.Path(file_okay=False, exists=True, path_type=Path), default=Path("."),
              show_default=True, help="Folder put first on sys.path to import ENTRY.")
@click.option("--threads", default=4, show_default=True, type=WholeNumber(1, 64),
              help="Requests answered at once (one per episode running against this server).")
def agent_serve_cmd(entry: str, port: int, host: str, options: tuple, app_dir: Path, threads: int) -> None:
    """Serve the Python agent ENTRY (package.module:factory) over HTTP/JSON, for `--kind remote` agents.

    The protocol (skillforge-agent/1: /reset, /act, /close) is in docs/rollout.md "Remote agents"."""
    from ..agents.python_agent import ENTRY
    from ..agents.serve import serve

    if not ENTRY.match(entry):
        raise click.ClickException(f"entry {entry!r} must look like package.module:factory")
    try:
        serve(entry, port, host, dict(options), str(app_dir.resolve()), threads,
              ready=lambda m: click.echo(m, err=True))
    except AgentFailed as e:
        raise click.ClickException(str(e)) from None
    except OSError as e:  # the port is taken, or not ours to listen on
        raise click.ClickException(f"cannot listen on {host}:{port}: {e.strerror or e}") from None
