# prolong: the two commands of the README, plus the checks `make test` runs.
#
# Everything `make run` and `make test` install is locked in uv.lock (see docs/development.md):
# uv itself, at UV_VERSION, goes into .tools/ with the machine's Python; every command then
# runs `uv sync --locked`, which makes .venv exactly the lock (in well under a second when it
# already is) and fails if the lock is stale against pyproject.toml. No Python is downloaded:
# the machine's `python3` is used.
# --compile-bytecode: the .pyc files are written once, at install; where the environment
# sets PYTHONDONTWRITEBYTECODE (as this workplace's does), every `prolong` process would
# otherwise compile some 2,000 modules again (9 of the 17 s of a 3 s `prolong run`).
PYTHON     ?= python3
UV_VERSION := 0.13.15
TOOLS      := .tools
UV         := $(TOOLS)/bin/uv
UV_STAMP   := $(TOOLS)/.uv-$(UV_VERSION)
VENV       := .venv
BIN        := $(VENV)/bin
EXTRAS     := --extra test --extra bench
SYNC       := $(UV) sync --locked $(EXTRAS) --python $(PYTHON) --quiet --compile-bytecode
LATEST     := .venv-latest
PYTEST     := -q -n auto --durations=15

export UV_PYTHON_DOWNLOADS := never
export UV_PYTHON_PREFERENCE := only-system
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: run test test-long test-latest lock versions sync check lint typecheck clean

$(UV_STAMP):
	@rm -rf $(TOOLS)
	@$(PYTHON) -m venv $(TOOLS)
	@$(TOOLS)/bin/python -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)
	@touch $(UV_STAMP)

# .venv made exactly the lock, every time (a package removed or added by hand is undone)
sync: $(UV_STAMP)
	@$(SYNC)

run: sync
	$(BIN)/prolong run

lint: sync
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: sync
	$(BIN)/mypy

check: lint typecheck

# the suite, with the long randomized campaigns in their short form (see tests/conftest.py)
test: check
	$(BIN)/python -m pytest $(PYTEST)

# the same suite with the campaigns in full (the 2,000-case input corpus, 50 kills, ...)
test-long: check
	$(BIN)/python -m pytest $(PYTEST) --full-campaigns

# the versions installed, one a line (CI prints them first)
versions: sync
	@echo "python $$($(BIN)/python -c 'import platform; print(platform.python_version())')"
	@$(UV) --version
	@$(UV) pip list --python $(BIN)/python --format freeze

# refresh the lock: the newest versions pyproject.toml's ranges allow (then `make test`)
lock: $(UV_STAMP)
	$(UV) lock --upgrade --python $(PYTHON)

# do the ranges still work? the newest versions they allow, in .venv-latest (not the lock)
test-latest: $(UV_STAMP)
	rm -rf $(LATEST)
	$(UV) venv --quiet --python $(PYTHON) $(LATEST)
	$(UV) pip install --quiet --python $(LATEST)/bin/python --upgrade -e '.[test,bench]'
	$(UV) pip list --python $(LATEST)/bin/python --format freeze
	$(LATEST)/bin/ruff check .
	$(LATEST)/bin/ruff format --check .
	$(LATEST)/bin/mypy
	$(LATEST)/bin/python -m pytest $(PYTEST)

clean:
	rm -rf $(VENV) $(LATEST) $(TOOLS) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
