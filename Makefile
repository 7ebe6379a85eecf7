# Two commands on a fresh machine: `make run` and `make test` (see README).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: run test test-fast lint clean maps firmware

$(BIN)/python:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "topotrack needs Python >= 3.11; set PYTHON=python3.11 (or newer)")'
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed-run: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	@touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $@ $(VENV)/.installed-run

# The main job on the built-in factory map: draw it, plan a transport (Dijkstra, then the route
# memory), its trajectory, then drive the transport (around an obstacle) and the thesis' tour.
run: $(VENV)/.installed-run
	@mkdir -p $(OUT)
	$(BIN)/topotrack maps
	$(BIN)/topotrack map show factory --png $(OUT)/factory.png
	$(BIN)/topotrack plan factory B K --memory $(OUT)/route_memory.sqlite3
	$(BIN)/topotrack plan factory B K --memory $(OUT)/route_memory.sqlite3 --json
	$(BIN)/topotrack trajectory factory B K --precision high --png $(OUT)/trajectory_B_K.png --json > $(OUT)/trajectory_B_K.json
	$(BIN)/topotrack run factory B K --memory $(OUT)/route_memory.sqlite3 --mode dynamic --faults light --obstacle T13@0.5 --png $(OUT)/transport_B_K.png --gif $(OUT)/transport_B_K.gif
	$(BIN)/topotrack inspect factory --tour B,C,M,J,K,L,M,G,H,I,M,D,E,F,M,A,B --mode dynamic --faults light --png $(OUT)/tour.png --json

# Everything (CI runs this): the linter, then every test.
test: lint
	$(BIN)/python -m pytest

# The developer's loop: the linter and the tests not marked slow (browser, Ray, firmware, cold
# compiles, reproduce, bench, long fuzzing): a few minutes instead of the whole run.
test-fast: lint
	$(BIN)/python -m pytest -m "not slow"

lint: $(VENV)/.installed-test
	$(BIN)/ruff format --check src tests tools examples
	$(BIN)/ruff check src tests tools examples

# The ASURO firmware for a transport, built with avr-gcc (apt-get install gcc-avr avr-libc binutils-avr):
# make firmware MAP=factory START=B GOAL=K [FIRMWARE=out/firmware]
MAP ?= factory
START ?= B
GOAL ?= K
FIRMWARE ?= $(OUT)/firmware
firmware: $(VENV)/.installed-run
	$(BIN)/topotrack firmware $(MAP) $(START) $(GOAL) --out $(FIRMWARE) --build

# Regenerate the built-in maps from the thesis text (needs ../shared/seed/thesis.txt).
maps: | $(BIN)/python
	$(BIN)/python tools/make_builtin_maps.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .hypothesis
