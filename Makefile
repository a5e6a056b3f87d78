# The two commands a newcomer runs: `make demo` and `make test`. Each sets everything up first.
VENV ?= .venv
BIN := $(VENV)/bin
SRC := src tests benchmarks

.PHONY: setup demo test lint typecheck pytest wheel-smoke clean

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
	$(BIN)/pytest --durations=30

# Build the wheel, install it into a fresh environment and run dominfer from there (offline).
wheel-smoke:
	@VENV=$(VENV) bash scripts/wheel_smoke.sh

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
