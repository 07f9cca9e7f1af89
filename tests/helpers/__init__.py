"""Plain helper modules the test areas share, imported by their rootdir-based name (``from tests.helpers.videos
import h264_with_metadata``); fixtures stay in the conftest.py files. Why a package: see [tool.pytest.ini_options]
in pyproject.toml.

- ``arena``: a populated web instance (agents, tasks, real H.264 videos), signed-in clients, bearer headers
- ``rows``: judgments inserted as real rows (agents, videos, study, annotators, assignments)
- ``videos``: real video files (H.264 with agent-naming metadata, OpenCV mp4v, VP9, corrupt) and a decoder probe
- ``rollout``: `evalapp ...` run in-process, the rollout rows of a database, the files of a video store, a clip
- ``sim``: staging the embedded world (give an item, place the player, step with one action)
- ``browser``: the app served by waitress in a thread, Debian's Chromium (plain or on a profile), a signed-in
  page, screenshots
- ``instance``: the initialised instance that the ``make_instance`` fixture of tests/conftest.py returns
"""
