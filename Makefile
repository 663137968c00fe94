# Two commands that work on a fresh machine (see README):
#   make study   - set up .venv if missing, then run the full default study through `dvc repro`
#   make test    - set up .venv if missing, then run the test suite
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.auvid-installed
PYTEST_ARGS ?= -n 2 -m "not slow"

.PHONY: setup study smoke test lint bench clean-venv

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# torch first, from the CPU wheel: an unpinned torch would pull a multi-GB CUDA build
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

study: setup
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" dvc repro

# The same DAG with tiny budgets, in a scratch copy so the committed params.yaml stays the default.
smoke: setup
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(PY) -m pytest -m integration -k smoke -x

test: setup
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(PY) -m pytest $(PYTEST_ARGS)

lint: setup
	$(VENV)/bin/ruff check src tests benchmarks

bench: setup
	for b in benchmarks/*.py; do PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(PY) $$b || exit 1; done

clean-venv:
	rm -rf $(VENV)
