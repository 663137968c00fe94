# Two commands that work on a fresh machine (see README):
#   make study   - set up .venv if missing, then run the full default study through `dvc repro`
#   make test    - set up .venv if missing, then run the test suite
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.auvid-installed
PYTEST_ARGS ?= -n 2 -m "not slow"

.PHONY: setup study smoke test lint bench bench-compare clean-venv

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
	$(VENV)/bin/ruff check src tests benchmarks experiments

# The asv suite (asv.conf.json, benchmarks/asv_bench): `bench` on the working tree in .venv,
# `bench-compare` builds BASE and HEAD into .asv/env and lists what changed (benchmarks/README.md).
BASE ?= HEAD~1
bench: setup
	test -f ~/.asv-machine.json || $(VENV)/bin/asv machine --yes >/dev/null
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/asv run --python=same --show-stderr

bench-compare: setup
	test -f ~/.asv-machine.json || $(VENV)/bin/asv machine --yes >/dev/null
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" $(VENV)/bin/asv continuous --show-stderr $(BASE) HEAD

clean-venv:
	rm -rf $(VENV)
