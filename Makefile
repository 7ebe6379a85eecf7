# Two commands on a fresh machine: `make run` and `make test` (see README).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: run test clean maps

$(BIN)/python:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "topotrack needs Python >= 3.11; set PYTHON=python3.11 (or newer)")'
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed-run: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	@touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $@ $(VENV)/.installed-run

# The main job on the built-in factory map: draw it, plan a transport, show the route memory.
run: $(VENV)/.installed-run
	@mkdir -p $(OUT)
	$(BIN)/topotrack maps
	$(BIN)/topotrack map show factory --png $(OUT)/factory.png
	$(BIN)/topotrack plan factory B K --memory $(OUT)/route_memory.sqlite3
	$(BIN)/topotrack plan factory B K --memory $(OUT)/route_memory.sqlite3 --json
	$(BIN)/topotrack memory show factory --memory $(OUT)/route_memory.sqlite3

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest

# Regenerate the built-in maps from the thesis text (needs ../shared/seed/thesis.txt).
maps: | $(BIN)/python
	$(BIN)/python tools/make_builtin_maps.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .hypothesis
