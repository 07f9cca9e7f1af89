"""What the browser tests share: the app served by waitress in a thread, Debian's Chromium driven by Playwright
(``executable_path=shutil.which("chromium")``, never `playwright install`), a signed-in page, and screenshots that
also go to $EVALAPP_SCREENSHOTS when set (for a person to look at)."""
from __future__ import annotations

import os
import shutil
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

# Quiet and deterministic: no GPU, no QUIC, no first-run UI, nothing fetched in the background
CHROMIUM_ARGS = ("--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync")
AUTOPLAY = "--autoplay-policy=no-user-gesture-required"  # videos start without a click, as the judge page expects
SIZES = {"desktop": (1280, 720), "phone": (390, 844)}  # the two sizes every changed page is looked at


# /judge has served a pair. typeof first: right after a click that navigates, the new page's script may not have run
# yet, and a predicate that throws (judgeState undefined) makes wait_for_function fail instead of polling again.
PAIR_SERVED = "() => typeof window.judgeState === 'function' && window.judgeState().assignment !== null"


def chromium_executable() -> str:
    exe = shutil.which("chromium")
    if not exe:
        pytest.fail("Debian chromium is not installed (`make chromium` or `apt-get install -y chromium`); "
                    "deselect browser tests with -m 'not browser'")
    return exe


def _args(autoplay: bool) -> list[str]:
    return [*CHROMIUM_ARGS, AUTOPLAY] if autoplay else list(CHROMIUM_ARGS)


@contextmanager
def serving(app, threads: int = 4, **options) -> Iterator[str]:
    """The app served by waitress (what `make run` serves with) on a free loopback port; yields its base URL.
    ``options`` are waitress's own (``clear_untrusted_proxy_headers=False``, as `evalapp serve` passes behind a
    trusted proxy)."""
    from waitress import create_server

    server = create_server(app, host="127.0.0.1", port=0, threads=threads, **options)
    closing = threading.Event()

    def run() -> None:
        # close() from this thread can pull a socket out from under the loop's select(): that error, once closing
        # was asked for, is the end of the loop, not a failure of the test
        try:
            server.run()
        except (OSError, ValueError):
            if not closing.is_set():
                raise

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.effective_port}"
    finally:
        closing.set()
        server.close()
        thread.join(timeout=5)


@contextmanager
def served_arena(app, incoming: Path, **videos) -> Iterator[tuple]:
    """The app with videos made in ``incoming`` and imported (``Arena.import_videos(incoming, **videos)``), served
    as :func:`serving` does: the :class:`~tests.helpers.arena.Arena` and the base URL."""
    from tests.helpers.arena import Arena

    arena = Arena(app, Path(app.config["VIDEO_DIR"]))
    arena.import_videos(incoming, **videos)
    with serving(app) as base:
        yield arena, base


@contextmanager
def chromium(*, autoplay: bool = False) -> Iterator:
    """A headless Chromium ``Browser`` (each ``new_context``/``new_page`` starts with no cookies)."""
    from playwright.sync_api import sync_playwright

    exe = chromium_executable()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, headless=True, args=_args(autoplay))
        try:
            yield browser
        finally:
            browser.close()


@contextmanager
def chromium_profile(profile: Path, *, autoplay: bool = False, **options) -> Iterator:
    """A headless Chromium ``BrowserContext`` on the user profile folder ``profile`` (its pages share cookies);
    ``options`` are Playwright's context options (``viewport=...``)."""
    from playwright.sync_api import sync_playwright

    exe = chromium_executable()
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(user_data_dir=str(profile), executable_path=exe, headless=True,
                                                   args=_args(autoplay), **options)
        try:
            yield ctx
        finally:
            ctx.close()


def signed_in_page(opener, base: str, token: str, **page_options):
    """A new page of ``opener`` (a Browser or a BrowserContext) that opened the annotator's login link
    (which redirects to /judge); ``page_options`` are Playwright's ``new_page`` options (``viewport=...``)."""
    page = opener.new_page(**page_options)
    response = page.goto(f"{base}/login/{token}")
    assert response is not None and response.status == 200, (response and response.status, page.url)
    return page


def shoot(page, tmp_path: Path, name: str, *, full_page: bool = False) -> Path:
    """A screenshot ``name``.png in ``tmp_path``, copied to $EVALAPP_SCREENSHOTS when set; its path."""
    path = tmp_path / f"{name}.png"
    page.screenshot(path=str(path), full_page=full_page)
    out = os.environ.get("EVALAPP_SCREENSHOTS")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, Path(out) / path.name)
    return path
