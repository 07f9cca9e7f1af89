# The two set-up commands (see README.md):  `make run`  and  `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
HOST ?= 127.0.0.1
PORT ?= 5000

.PHONY: run test test-slow install install-test chromium postgresql bench

$(VENV)/.base: pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q -e .
	touch $@

$(VENV)/.test: $(VENV)/.base
	$(BIN)/pip install -q -e '.[test]'
	touch $@

install: $(VENV)/.base
install-test: $(VENV)/.test

# Debian's chromium for the browser tests (never `playwright install`).
chromium:
	@command -v chromium >/dev/null 2>&1 || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

# Debian's PostgreSQL for the PostgreSQL copies of the store, web and CLI suites: the tests initdb a throwaway
# cluster of their own (tests/helpers/postgres.py); the package's own service is not used. Where it cannot be
# installed, those tests are skipped and say why.
postgresql:
	@ls /usr/lib/postgresql/*/bin/pg_ctl >/dev/null 2>&1 || command -v pg_ctl >/dev/null 2>&1 || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null; } || \
	  echo "make: Debian's postgresql could not be installed; the PostgreSQL tests will be skipped"

# Create/upgrade the database, make demo videos if there are none, start the worker, serve the app.
run: $(VENV)/.base
	$(BIN)/evalapp up --host $(HOST) --port $(PORT)

# --database: the store, web and CLI suites run on SQLite and on a throwaway PostgreSQL; -rs prints why any skipped.
test: $(VENV)/.test chromium postgresql
	$(BIN)/ruff check .
	$(BIN)/pytest -n 2 -q -rs --database=sqlite,postgresql

test-slow: $(VENV)/.test chromium postgresql
	OMP_NUM_THREADS=1 $(BIN)/pytest -n 2 -q -rs -m slow --database=sqlite,postgresql  # one BLAS/torch thread per xdist worker: 2 workers on 2 cores

bench: $(VENV)/.test
	for b in benchmarks/[!_]*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done  # _*.py: shared modules
