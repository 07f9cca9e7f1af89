"""The test suite, a package: every folder under tests/ has an __init__.py (see [tool.pytest.ini_options] in
pyproject.toml), shared helpers live in tests/helpers/, fixtures in the conftest.py files."""
