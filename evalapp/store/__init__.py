"""Persistence, and only that: the models, engine setup, migrations and the video store; every query of the app
lives here and returns typed rows (named tuples, dataclasses or plain values). The rules that use them are
``evalapp.arena``'s; the web opens the app's :class:`~evalapp.store.db.Database` (``evalapp.web.db``)."""
