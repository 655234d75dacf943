# smehs-sym: the two commands are `make report` and `make test`.
# Each sets up .venv on a fresh machine (and the system toolchains the tests need).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: report test test-fast bench lint system-deps clean

# The tests run on every core (pytest-xdist; PYTEST_WORKERS=0: in one process): whole files
# per worker (--dist loadfile: a module's fixtures are built once). A crashed worker ends the
# run with the test it was running reported (--max-worker-restart=0): xdist's loadfile
# scheduler re-runs that test on a replacement and can deadlock re-assigning its files.
# The whole session is bounded too (coreutils timeout, exit 124): a hang outside any test
# (e.g. at the session's exit) must end a CI job, not stall it.
PYTEST_WORKERS ?= auto
PYTEST_SESSION_LIMIT ?= 3600
PYTEST := timeout -k 60 $(PYTEST_SESSION_LIMIT) $(PY) -m pytest -q -n $(PYTEST_WORKERS) \
	--dist loadfile --max-worker-restart=0

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# System packages for the C tests (cross compiler, QEMU, valgrind); installed only
# where missing, with apt-get (root on the project's machines).
system-deps:
	@bash .ci/system-deps.sh

report: $(STAMP) system-deps
	$(PY) analysis/report.py --out report

test: $(STAMP) system-deps
	$(PY) -m ruff check .
	$(PYTEST)

test-fast: $(STAMP)
	$(PYTEST) -m "not slow"

bench: $(STAMP) system-deps
	$(PY) analysis/benchmark.py

lint: $(STAMP)
	$(PY) -m ruff check .

clean:
	rm -rf report build .pytest_cache
