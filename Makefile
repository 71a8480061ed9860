# The README's two set-up commands: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint typecheck pytest venv bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/hsplan validate scenes/*.yaml
	$(BIN)/hsplan plan scenes/p1_table.yaml --planner harmonious --time 10 --plot results/p1_table-harmonious-0.png

lint: $(STAMP)
	$(BIN)/ruff check hsplan tests benchmarks
	$(BIN)/ruff format --check hsplan tests benchmarks

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP)
	$(BIN)/pytest -q

test: lint typecheck pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/collision.py
	$(BIN)/python benchmarks/engine.py
	$(BIN)/python benchmarks/nn.py
	$(BIN)/python benchmarks/regions.py
	$(BIN)/python benchmarks/scale.py

clean:
	rm -rf $(VENV) build *.egg-info .mypy_cache .pytest_cache .ruff_cache
