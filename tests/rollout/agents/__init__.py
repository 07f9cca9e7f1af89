"""Researchers ' agents the python and remote kinds are tested with (imported by their entry, never mocked)."""
