# The two commands a newcomer runs: `make demo` and `make test`. Each sets everything up first.
VENV ?= .venv
BIN := $(VENV)/bin
SRC := src tests benchmarks

.PHONY: setup demo test lint typecheck pytest clean

setup:
	@bash scripts/setup.sh

demo: setup
	@bash scripts/demo.sh

test: setup lint typecheck pytest

lint:
	$(BIN)/ruff check $(SRC)
	$(BIN)/ruff format --check $(SRC)

typecheck:
	$(BIN)/mypy

pytest:
	$(BIN)/pytest

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
