# smehs-sym: the two commands are `make report` and `make test`.
# Each sets up .venv on a fresh machine (and the system toolchains the tests need).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: report test test-fast bench lint system-deps clean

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
	$(PY) -m pytest -q

test-fast: $(STAMP)
	$(PY) -m pytest -q -m "not slow"

bench: $(STAMP) system-deps
	$(PY) analysis/benchmark.py

lint: $(STAMP)
	$(PY) -m ruff check .

clean:
	rm -rf report build .pytest_cache
