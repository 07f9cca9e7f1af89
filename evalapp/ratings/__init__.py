"""Ratings as pure array functions: Elo, TrueSkill, Bradley-Terry with intervals, leaderboards, scheduling,
annotator agreement and simulation. Imports neither Flask nor the database: callers adapt rows to arrays.

Judgments are three arrays in judging order: ``a: int64[n]``, ``b: int64[n]`` (agent indices) and
``score: float64[n]`` (1.0 = a won, 0.0 = b won, 0.5 = tie). See docs/ratings.md.
"""
