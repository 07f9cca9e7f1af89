"""The domain layer: the rules of the arena, between the store (SQL only) and the web and CLI (thin adapters).

No SQL and no Flask here: these modules call ``evalapp.store`` functions, which return typed rows, and
``evalapp.ratings``, which takes arrays.

``schedulers``   the one registry of pair schedulers; ``pairs`` (what a scheduler sees, the uniform rule),
               ``adaptive`` (balanced / active over videos)
``serving``      which pair an annotator judges next (``/api/next``), ``candidates`` and ``cache`` behind it
``judgments``    what a valid judgment is, recording one (``/api/judgments``); ``videos``: blinded video tokens
``studies``      what a study may be: its fields checked against the agents, tasks and schedulers that exist
``leaderboards`` the ratings of the judgments; ``exports``: the de-blinded record
``programmatic`` the leaderboard of rubric levels (each pair of videos judged by its levels) and its agreement
               with the human judgments
``quality``      annotator quality and gold pairs; ``overview``: the admin home page's counts
"""
