# Two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast test-deep clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/scara-traj bench

test: $(STAMP)
	$(BIN)/ruff check scara_traj scara_traj_entry tests benchmarks
	MPLBACKEND=Agg $(BIN)/python -m pytest -q --durations=20

# The suite without the tests marked `slow` (the quick loop while developing).
test-fast: $(STAMP)
	$(BIN)/ruff check scara_traj scara_traj_entry tests benchmarks
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m "not slow"

# Hypothesis's exploratory profile: random draws, ten times the examples (see tests/hyp.py).
test-deep: $(STAMP)
	MPLBACKEND=Agg SCARA_TRAJ_HYPOTHESIS=deep $(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) build *.egg-info
