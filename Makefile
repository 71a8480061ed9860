# The README's two set-up commands: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint typecheck docs pytest wheel-check venv bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

DEMO := results/p1_table-harmonious-0

demo: $(STAMP)
	@echo "==> the bundled scenes: robot, start and goal of each"
	@$(BIN)/hsplan validate scenes/*.yaml
	@echo "==> problem 1 with the harmonious planner (10 s)"
	@mkdir -p results
	@$(BIN)/hsplan plan p1_table --planner harmonious --time 10 --out $(DEMO).json --plot $(DEMO).png --html $(DEMO).html
	@$(BIN)/hsplan export $(DEMO).json --format csv --out $(DEMO).csv
	@echo "==> demo done: result $(DEMO).json, trajectory $(DEMO).csv, picture $(DEMO).png, 3D replay $(DEMO).html (open it in a browser)"

lint: $(STAMP)
	$(BIN)/ruff check hsplan tests benchmarks scripts examples
	$(BIN)/ruff format --check hsplan tests benchmarks scripts examples

typecheck: $(STAMP)
	$(BIN)/mypy

# The documentation site, built strictly (a broken link, anchor or cross-reference fails it);
# NO_MKDOCS_2_WARNING quiets mkdocs-material's banner about MkDocs 2.0.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir build/site

# One worker per core (at most four: each holds its own robots and scenes), a test file per
# worker at a time so that module fixtures are built once.
pytest: $(STAMP)
	$(BIN)/pytest -q -n auto --maxprocesses 4 --dist loadfile

wheel-check: $(STAMP)
	PYTHON=$(PYTHON) .ci/wheel-check

test: lint typecheck docs pytest wheel-check

bench: $(STAMP)
	$(BIN)/python benchmarks/collision.py
	$(BIN)/python benchmarks/engine.py
	$(BIN)/python benchmarks/nn.py
	$(BIN)/python benchmarks/regions.py
	$(BIN)/python benchmarks/scale.py

clean:
	rm -rf $(VENV) build dist *.egg-info .mypy_cache .pytest_cache .ruff_cache
