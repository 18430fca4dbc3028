# prolong: the two commands of the README, plus the checks `make test` runs.
#
# Everything `make run` and `make test` install is locked in uv.lock (see docs/development.md):
# uv itself, at the version below, goes into .tools/ with the machine's Python; `uv sync
# --locked` then makes .venv exactly the lock (and fails if the lock is stale against
# pyproject.toml). No Python is downloaded: the machine's `python3` is used.
PYTHON     ?= python3
UV_VERSION := 0.13.15
TOOLS      := .tools
UV         := $(TOOLS)/bin/uv
VENV       := .venv
BIN        := $(VENV)/bin
STAMP      := $(VENV)/.installed
LATEST     := .venv-latest
PYTEST     := -q --durations=15

export UV_PYTHON_DOWNLOADS := never
export UV_PYTHON_PREFERENCE := only-system
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: run test test-long test-latest lock versions bench-deps check lint typecheck clean

$(UV):
	$(PYTHON) -m venv $(TOOLS)
	$(TOOLS)/bin/python -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

$(STAMP): $(UV) pyproject.toml uv.lock
	$(UV) sync --locked --extra test --python $(PYTHON) --quiet
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/prolong run

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/mypy

check: lint typecheck

# the suite, with the long randomized campaigns in their short form (see tests/conftest.py)
test: $(STAMP) check
	$(BIN)/python -m pytest $(PYTEST)

# the same suite with the campaigns in full (the 2,000-case input corpus, 50 kills, ...)
test-long: $(STAMP) check
	$(BIN)/python -m pytest $(PYTEST) --full-campaigns

# the benchmarks' optional peers (cvxpy), at the lock's versions too
bench-deps: $(STAMP)
	$(UV) sync --locked --extra test --extra bench --python $(PYTHON) --quiet

# the versions installed, one a line, after checking that .venv is exactly the lock (CI prints
# them first)
versions: $(STAMP)
	@$(UV) sync --locked --extra test --python $(PYTHON) --check --quiet \
		|| { echo ".venv differs from uv.lock"; exit 1; }
	@echo "python $$($(BIN)/python -c 'import platform; print(platform.python_version())')"
	@$(UV) --version
	@$(UV) pip list --python $(BIN)/python --format freeze

# refresh the lock: the newest versions pyproject.toml's ranges allow (then `make test`)
lock: $(UV)
	$(UV) lock --upgrade --python $(PYTHON)

# do the ranges still work? the newest versions they allow, in .venv-latest (not the lock)
test-latest: $(UV)
	rm -rf $(LATEST)
	$(UV) venv --quiet --python $(PYTHON) $(LATEST)
	$(UV) pip install --quiet --python $(LATEST)/bin/python --upgrade -e '.[test]'
	$(UV) pip list --python $(LATEST)/bin/python --format freeze
	$(LATEST)/bin/ruff check .
	$(LATEST)/bin/ruff format --check .
	$(LATEST)/bin/mypy
	$(LATEST)/bin/python -m pytest $(PYTEST)

clean:
	rm -rf $(VENV) $(LATEST) $(TOOLS) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
