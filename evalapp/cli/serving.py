"""``evalapp serve | up``: the app under waitress; ``up`` also prepares a fresh instance (``make run``)."""
from __future__ import annotations

import gc
import logging
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from .params import WholeNumber
if TYPE_CHECKING:  # loaded by the commands that serve, not for `evalapp --help`
    from flask import Flask

    from ..store.db import Database
from .data import run_init
from .instance import _app, _cfg, _db, _instance, base_url, login_link
from .processes import reuse_port_socket
from .server_url import forget_server, record_server


# How long a thread may hold the GIL while another waits for it (Python's default: 5 ms). A server process is
# waitress's I/O thread plus its worker threads: each request hands the GIL back and forth several times, and at
# 5 ms a thread back from a socket or SQLite call waits behind whichever thread is running Python. One process
# flat out (`benchmarks/app.py --processes 1 --think 0 --clients 2 --seconds 20`): 81.5 judgments/s at 5 ms,
# 91.0 at 1 ms, 90.0 at 0.2 ms, 75.3 at 20 ms.
GIL_SWITCH_INTERVAL_S = 0.001


def tune_for_serving() -> None:
    """Process-wide settings of a serving process, once it has imported everything and warmed its caches.

    The GIL switch interval (above). Then ``gc.freeze()``: the ~90,000 objects alive after start-up (modules, the app,
    the caches) move to a generation the collector never walks again. Without it every full collection walks them
    all, a pause of 23 ms on an idle process and 45-164 ms under load, one or two per process every 40 s, in which
    none of the process's threads runs (timed with gc.callbacks in `benchmarks/app.py --processes 4 --rate 140`;
    with the freeze there were none).
    """
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    gc.collect()
    gc.freeze()


def serve_app(app: Flask, host: str, port: int, threads: int = 8, reuse_port: bool = False) -> None:
    """Serve ``app`` with waitress; ``reuse_port``: on a socket bound with SO_REUSEPORT, beside the other
    processes of ``serve --processes`` (evalapp.cli.processes)."""
    import waitress

    from ..arena.serving import warm_up
    from .thread_share import FairDispatcher

    # EVALAPP_LOG_LEVEL=INFO also shows each adaptive-scheduler queue fill (evalapp.arena.adaptive) on stderr
    logging.basicConfig(level=os.environ.get("EVALAPP_LOG_LEVEL", "WARNING").upper(),
                        format="%(asctime)s %(process)d %(name)s %(levelname)s %(message)s")

    # Build the pair-serving caches (and an adaptive study's live ratings) before the first request.
    warmed = warm_up(app.extensions["evalapp.db"])
    tune_for_serving()
    if warmed:
        click.echo(f"warmed pair serving for: {', '.join(warmed)}")
    click.echo(f"serving on {base_url(host, port)} (waitress, {threads} threads; Ctrl+C stops)")
    # waitress reads a whole body before the app sees it: a Content-Length above the largest body any route takes
    # is refused (413) by waitress from the headers alone; the app's own limits (MAX_CONTENT_LENGTH) do the rest.
    largest = max(int(app.config["MAX_CONTENT_LENGTH"]), int(app.config["MAX_UPLOAD_BYTES"]))
    where = {"sockets": [reuse_port_socket(host, port)]} if reuse_port else {"host": host, "port": port}
    play_port = int(os.environ.get("EVALAPP_PLAY_PORT") or 0)
    if reuse_port and play_port and os.environ.get("EVALAPP_PLAY_OWNER"):
        where["sockets"].append(reuse_port_socket("127.0.0.1", play_port))  # where the others forward /api/play/
    elif reuse_port and play_port:
        app.config["PLAY_FORWARD_PORT"] = play_port
    # waitress drops X-Forwarded-* unless told otherwise; the app believes them only from EVALAPP_TRUSTED_PROXIES
    # (evalapp.web.addresses), so with that set they are passed through to it
    proxied = {"clear_untrusted_proxy_headers": False} if app.config.get("TRUSTED_PROXIES") else {}
    record_server(app.config["INSTANCE"], base_url(host, port))  # the CLI's links use this address from now on
    try:
        waitress.serve(app, threads=threads, ident="evalapp", max_request_body_size=largest + 1, **where, **proxied,
                       _dispatcher=FairDispatcher(threads))
    finally:
        forget_server(app.config["INSTANCE"])


@click.command("serve", epilog="Example: evalapp serve --host 0.0.0.0 --port 8080")
@click.option("--host", default="127.0.0.1", show_default=True)
@click.option("--port", default=5000, show_default=True, type=WholeNumber(1, 65535))
@click.option("--threads", default=8, show_default=True, type=WholeNumber(1, 256), help="Threads per process.")
@click.option("--processes", default=1, show_default=True, type=WholeNumber(1, 64),
              help="Server processes sharing the port (SO_REUSEPORT); judging state is shared through the database.")
@click.option("--reuse-port", is_flag=True, hidden=True)  # one child of --processes
@click.pass_context
def serve_cmd(ctx: click.Context, host: str, port: int, threads: int, processes: int, reuse_port: bool) -> None:
    """Serve the app with waitress (a production WSGI server); see docs/deploy.md for several processes."""
    _db(ctx)
    if processes > 1:
        from .processes import serve_processes

        try:
            status = serve_processes(Path(_cfg(ctx)["INSTANCE"]), host, port, threads, processes, click.echo)
        except OSError as e:
            raise click.ClickException(str(e)) from None
        ctx.exit(status)
    serve_app(_app(ctx), host, port, threads, reuse_port=reuse_port)


def admin_link(db: Database, url: str) -> str:
    """A working admin sign-in link: the admin "admin" is created on the first start, and on every later start gets
    a new link, with every session and Bearer token of the earlier links ended (a new credential generation).

    Why rotate rather than keep: tokens are stored only hashed, so keeping the link would mean writing it down in
    plain text somewhere; and a link printed to a terminal (scrollback, logs, a shared screen) is the one most
    likely to leak, so a restart is a natural point to end it. The cost: an admin signed in before a restart signs
    in again with the new link. A disabled or removed "admin" is refused (AccessEnded), never silently revived."""
    from ..store.annotators import AnnotatorExists, NoSuchAnnotator, create_annotator, new_token

    try:
        _, token = create_annotator(db, "admin", True)
    except AnnotatorExists:
        try:
            _, token = new_token(db, "admin", admin_only=True)
        except NoSuchAnnotator:  # someone named a non-admin annotator "admin"
            raise click.ClickException("the annotator 'admin' is not an admin; add one with "
                                       "`evalapp annotator add NAME --admin` and sign in with its link") from None
    return login_link(url, token)


@click.command("up", epilog="Example: evalapp up --port 8080")
@click.option("--host", default="127.0.0.1", show_default=True)
@click.option("--port", default=5000, show_default=True, type=WholeNumber(1, 65535))
@click.option("--no-serve", is_flag=True, help="Prepare everything and print the link, but do not serve.")
@click.pass_context
def up_cmd(ctx: click.Context, host: str, port: int, no_serve: bool) -> None:
    """Init, film demo rollouts in the embedded world if there are no videos, print an admin sign-in link,
    serve (with a worker for the rollout jobs started on /admin/jobs). (`make run`.)"""
    from ..rollout.demo import ensure_demo, start_worker, stop_worker
    from ..store.catalog import count_videos
    from ..arena.reformat import unformatted_count

    inst = _instance(ctx)
    click.echo(run_init(inst))
    if count_videos(inst.db) == 0:  # real rollouts in the embedded world (evalapp.rollout)
        click.echo(ensure_demo(inst.db, inst.config, echo=click.echo))
    stale = unformatted_count(inst.db)
    if stale:
        click.echo(f"{stale} stored videos are not in the serving format (stored before it) and are not served: "
                   "run `evalapp videos reformat`")
    click.echo("admin sign-in link (keep it private; the previous start's link and its sessions no longer work):")
    click.echo(admin_link(inst.db, base_url(host, port)))
    if not no_serve:
        worker = start_worker(inst.config["INSTANCE"])
        try:
            serve_app(_app(ctx), host, port)
        finally:
            stop_worker(worker)


COMMANDS = (serve_cmd, up_cmd)
