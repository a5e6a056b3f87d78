# The two commands a newcomer runs: `make demo` and `make test`. Each sets everything up first.
VENV ?= .venv
BIN := $(VENV)/bin
SRC := src tests benchmarks
# pytest processes (pytest-xdist); a test file stays on one, so its module fixtures are made once
TEST_WORKERS ?= 2

.PHONY: setup demo test lint typecheck pytest wheel-smoke docs clean

setup:
	@bash scripts/setup.sh

demo: setup
	@bash scripts/demo.sh

test: setup lint typecheck pytest wheel-smoke

lint:
	$(BIN)/ruff check $(SRC)
	$(BIN)/ruff format --check $(SRC)

typecheck:
	$(BIN)/mypy

pytest:
	$(BIN)/pytest -n $(TEST_WORKERS) --dist loadfile --durations=30

# The documentation site (docs/, mkdocs.yml) into site/: offline, strict (tests/test_docs.py
# builds it too, so `make test` checks it).
docs: setup
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

# Build the wheel, install it into a fresh environment and run dominfer from there (offline).
wheel-smoke:
	@VENV=$(VENV) bash scripts/wheel_smoke.sh

clean:
	rm -rf $(VENV) out site .pytest_cache .mypy_cache .ruff_cache
