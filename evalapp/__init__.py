"""SkillForge Arena: blinded paired human evaluation of Minecraft agents.

``create_app`` is the Flask application factory (flaskr style): configuration from the instance
folder, each subsystem hooked in by its ``init_app``, blueprints imported inside the factory.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Optional

if TYPE_CHECKING:  # Flask is imported by the factory, so that `evalapp --help` does not wait for it
    from flask import Flask

PROJECT_ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIR = Path(__file__).resolve().parent


def asset_folder(name: str) -> Path:
    """``templates`` or ``static``: the copy an installed wheel carries inside the package (``evalapp/templates``,
    ``evalapp/static``: pyproject.toml's force-include), else the clone's top-level folder (checkouts and editable
    installs). The package's own copy first: beside an installed package, ``site-packages/templates`` could be
    anyone's."""
    inside = PACKAGE_DIR / name
    return inside if inside.is_dir() else PROJECT_ROOT / name


def create_app(test_config: Optional[Mapping[str, Any]] = None) -> Flask:
    from flask import Flask

    from . import config, web
    from .web import db

    folder = Path((test_config or {}).get("INSTANCE") or config.instance_path())
    app = Flask(
        __name__,
        instance_path=str(folder),
        template_folder=str(asset_folder("templates")),
        static_folder=str(asset_folder("static")),
    )
    app.config.update(config.default_config(folder))
    if test_config is not None:
        app.config.update(test_config)
    if not app.config.get("SECRET_KEY"):
        app.config["SECRET_KEY"] = config.load_secret_key(folder)
    Path(app.config["VIDEO_DIR"]).mkdir(parents=True, exist_ok=True)

    db.init_app(app)
    web.init_app(app)  # blueprints, error handlers and CSRF protection
    return app
