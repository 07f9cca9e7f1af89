"""What every page shares in its wording: counts with the right plural, the name shown for the signed-in person (a
crowd participant's own id, not the annotator name made for them), and the icon browsers ask for at /favicon.ico."""
from __future__ import annotations

from flask import Blueprint, Flask, current_app, send_from_directory
from flask.typing import ResponseReturnValue

bp = Blueprint("pagetext", __name__)


def plural(n: object, word: str, many: str = "") -> str:
    """``1 video``, ``2 videos``, ``0 videos`` (``many``: an irregular plural)."""
    try:
        one = int(n) == 1  # type: ignore[call-overload]
    except (TypeError, ValueError):
        one = False
    return f"{n} {word if one else (many or word + 's')}"


def shown_name(name: str) -> str:
    """The name in the top bar: ``P0001`` for the participant annotator ``P0001@s4`` (the suffix is the app's
    bookkeeping: participant ids are unique per study), anyone else's name as it is."""
    head, sep, tail = name.rpartition("@s")
    return head if sep and head and tail.isdigit() else name


@bp.get("/favicon.ico")
def favicon() -> ResponseReturnValue:
    return send_from_directory(current_app.static_folder, "favicon.svg", mimetype="image/svg+xml", max_age=86400)


def init_app(app: Flask) -> None:
    app.add_template_filter(plural, "plural")
    app.add_template_filter(shown_name, "shown_name")
    app.register_blueprint(bp)
