# zmpwalk: the two commands of the README. Both set everything up from nothing
# (a virtual environment in .venv, the package installed in it).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin

.PHONY: demo test lint bench clean clean-cache

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(BIN)/zmpwalk walk --robot bundled --steps 10 --step-length 0.2 --out out/demo
	@echo "Results in out/demo: trajectory.csv joints.csv sim.csv sim_joints.csv summary.json walk.png report.html (walk.mp4 with offscreen OpenGL)"

lint: $(VENV)/.installed-test
	$(BIN)/ruff check src tests bench tools
	$(BIN)/ruff format --check src tests bench tools
	$(BIN)/mypy src/zmpwalk

test: lint
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-test
	$(BIN)/python bench/bench_pattern.py
	$(BIN)/python bench/bench_kinematics.py
	$(BIN)/python bench/bench_simulation.py
	$(BIN)/python bench/bench_online.py
	$(BIN)/python bench/bench_memory.py

clean: clean-cache
	rm -rf $(VENV) out .pytest_cache

# numba's compiled kernels (rebuilt on the next run, ~10 s)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
