# robtrack: `make run` and `make test` work on a fresh machine (they create .venv themselves).
# `make run` installs robtrack and what it needs to run; `make test` (and bench, report, lint)
# adds the development tools: pinocchio, Dask, hypothesis, ruff, pytest (about 1 GB more).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
CREATED := $(VENV)/.created
RUNTIME := $(VENV)/.installed-runtime
DEV := $(VENV)/.installed

.PHONY: venv run test bench report lint clean

venv: $(DEV)

$(CREATED):
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	touch $(CREATED)

$(RUNTIME): pyproject.toml | $(CREATED)
	$(BIN)/python -m pip install -e .
	touch $(RUNTIME)

$(DEV): pyproject.toml | $(CREATED)
	$(BIN)/python -m pip install -e ".[dev]"
	touch $(RUNTIME) $(DEV)

run: $(RUNTIME)
	$(BIN)/robtrack run configs/case1.yaml --out results/case1

# one test process per core, a test file per process at a time (its module fixtures run once);
# the cold suite is compile-bound, so this halves it on two cores
test: $(DEV)
	$(BIN)/python -m pytest -n auto --dist loadfile

bench: $(DEV)
	$(BIN)/python benchmarks/run.py

report: $(DEV)
	$(BIN)/robtrack report --out results/report

lint: $(DEV)
	$(BIN)/ruff check src tests benchmarks scripts
	$(BIN)/ruff format --check src tests benchmarks scripts

clean:
	rm -rf $(VENV) build src/*.egg-info
