"""Body limits: every route refuses a body over MAX_CONTENT_LENGTH with 413 from its Content-Length, before reading a
byte of it (signed in or not); an admin's reference upload has its own, larger limit."""
from __future__ import annotations

import io

import pytest

from tests.helpers.arena import CSRF_META, signed_in

MB = 1000 * 1000


class Body(io.RawIOBase):
    """A request body of ``size`` bytes made on demand (never held in memory), counting the bytes read of it."""

    def __init__(self, size: int):
        self.size, self.pos, self.read_bytes = size, 0, 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:  # the test client measures the stream with tell/seek
        return True

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        self.pos = {io.SEEK_SET: 0, io.SEEK_CUR: self.pos, io.SEEK_END: self.size}[whence] + offset
        return self.pos

    def readinto(self, buf) -> int:
        n = max(0, min(len(buf), self.size - self.pos))
        buf[:n] = (b"--x\r\n" + b"a" * n)[:n] if self.pos == 0 else b"a" * n
        self.pos += n
        self.read_bytes += n
        return n


def _post(client, path: str, size: int, headers: dict | None = None):
    body = Body(size)
    r = client.post(path, input_stream=body, content_length=size, headers=headers or {},
                    content_type="multipart/form-data; boundary=x")
    return r, body


ROUTES = ["/logout", "/api/judgments", "/admin/annotators", "/admin/gold", "/admin/studies",
          "/admin/references/collect_wood", "/admin/jobs", "/admin/annotators/1/disable", "/nope"]


@pytest.mark.parametrize("path", ROUTES)
def test_100_mb_unauthenticated_multipart_post_is_413_unread(empty_arena, path):
    r, body = _post(empty_arena.app.test_client(), path, 100 * MB)
    assert r.status_code == 413, (path, r.status_code)
    assert body.read_bytes == 0


def test_the_whole_app_has_a_limit_and_uploads_their_own(empty_arena):
    arena = empty_arena
    assert arena.app.config["MAX_CONTENT_LENGTH"] == 1024 * 1024
    assert arena.app.config["MAX_UPLOAD_BYTES"] == 64 * 1024 * 1024
    _, token = arena.annotator("annie")
    c = signed_in(arena.app, token)
    r, body = _post(c, "/admin/references/collect_wood", 2 * MB, {"X-CSRFToken": c.csrf})
    assert r.status_code == 413 and body.read_bytes == 0  # not an admin: the app-wide limit holds


def test_an_admin_upload_may_exceed_the_app_limit_up_to_its_own(empty_arena):
    arena = empty_arena
    _, token = arena.annotator("boss", is_admin=True)
    admin = signed_in(arena.app, token)
    csrf = CSRF_META.search(admin.get("/admin/jobs").get_data(as_text=True)).group(1)
    r, body = _post(admin, "/admin/references/collect_wood", 65 * 1024 * 1024, {"X-CSRFToken": csrf})
    assert r.status_code == 413 and body.read_bytes == 0
    junk = b"\x00" * (2 * MB)  # over the app-wide 1 MiB, under the upload limit: reaches the route, which says why
    r = admin.post("/admin/references/collect_wood", data={"csrf_token": csrf, "file": (io.BytesIO(junk), "x.mp4")},
                   content_type="multipart/form-data")
    assert r.status_code == 400, r.get_data(as_text=True)[:300]
