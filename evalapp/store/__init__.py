"""Persistence, and only that: the models, engine setup and migrations; every query of the app lives here and
returns typed rows (named tuples, dataclasses or plain values). The files are ``evalapp.media``'s and the file
formats ``evalapp.formats``'; the rules that use the rows are ``evalapp.arena``'s; the web opens the app's
:class:`~evalapp.store.db.Database` (``evalapp.web.db``)."""
