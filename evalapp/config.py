"""Where an instance lives and what it is configured with.

An *instance folder* holds everything that is this installation's own: the SQLite database,
the video store and a secret key generated on first run. ``EVALAPP_INSTANCE`` (or the CLI's
``--instance``) picks another folder; ``EVALAPP_DATABASE_URL`` another database.
"""
from __future__ import annotations

import os
import secrets
import tempfile
from pathlib import Path
from typing import Any, Mapping

DEFAULT_INSTANCE = Path.cwd() / "instance"


def instance_path() -> Path:
    return Path(os.environ.get("EVALAPP_INSTANCE") or DEFAULT_INSTANCE).resolve()


def load_secret_key(folder: Path) -> str:
    """Read the instance's secret key, creating a random one (mode 600) on first run."""
    path = folder / "secret_key"
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        # Several processes may start on a fresh folder at once (`serve --processes N`): each writes a whole key to a
        # file of its own (mkstemp: mode 600) and links it into place; the first link wins, the others read that
        # key. Nobody fails on an existing file or reads a half-written one.
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".secret_key.")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(secrets.token_hex(32))
            try:
                os.link(tmp, path)
            except FileExistsError:
                pass
        finally:
            os.unlink(tmp)
    return path.read_text().strip()


def default_config(folder: Path) -> dict:
    return {
        "INSTANCE": str(folder),
        "DATABASE_URL": os.environ.get("EVALAPP_DATABASE_URL") or f"sqlite:///{folder / 'evalapp.db'}",
        "VIDEO_DIR": str(folder / "videos"),
        "ANCHOR": "VPT(bc)",  # the paper anchors VPT(bc) at 1500
        "ANCHOR_RATING": 1500.0,
        "ELO_K": 8.0,  # the paper's update factor
        "ASSIGNMENT_TTL_S": 1800,  # an unanswered pair expires after 30 minutes (as BASALT's server)
        "TASK_FILES": [],  # extra task registry files (researchers' own tasks)
        "VIDEOS_PER_PAGE": 100,  # rows a page of /admin/videos shows (the CLI's `videos list` shows all)
        "ANNOTATORS_PER_PAGE": 100,  # rows a page of an admin list of annotators (or gold pairs) shows
        "QUALITY_MAX_AGE_S": 30.0,  # how old /admin/annotators' quality figures may be while judgments come in
        # proxies whose X-Forwarded-For is believed (addresses or networks, comma-separated; docs/deploy.md)
        "TRUSTED_PROXIES": os.environ.get("EVALAPP_TRUSTED_PROXIES", ""),
        # new crowd participants one client address may make (any study) within the window: a NAT'd lab of
        # people gets through, a script inventing ids does not
        "CROWD_NEW_PER_ADDRESS": int(os.environ.get("EVALAPP_CROWD_NEW_PER_ADDRESS") or 10),
        "CROWD_NEW_WINDOW_S": float(os.environ.get("EVALAPP_CROWD_NEW_WINDOW_S") or 600),
    }


def references_dir(cfg: Mapping[str, Any]) -> Path:
    """The folder of an instance's reference videos: ``REFERENCE_DIR``, else ``<instance>/references``."""
    return Path(cfg.get("REFERENCE_DIR") or Path(cfg["INSTANCE"]) / "references")
