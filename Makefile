# patterngen: every target is idempotent; `make test` and `make demo` set up on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup test test-explore soak demo lint format bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[lmi,test,fast,sweep]'
	touch $(STAMP)

test: setup
	HYPOTHESIS_PROFILE=ci $(BIN)/python -m pytest -q

# new random draws every run (the suite above is derandomized and cannot flake)
test-explore: setup
	HYPOTHESIS_PROFILE=explore $(BIN)/python -m pytest -q $(PYTEST_ARGS)

# ≥ 10⁴ random problems, each returned cost checked independently; counts → RESULTS.md
soak: setup
	$(BIN)/python -m benchmarks.soak $(SOAK_ARGS)

demo: setup
	$(BIN)/patterngen demo cart-pendulum --out demo-out

lint: setup
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

format: setup
	$(BIN)/ruff format src tests benchmarks
	$(BIN)/ruff check --fix src tests benchmarks

# slycot (GPL) only here, for the h2syn comparison; never in the default install
bench: setup
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	$(BIN)/python -m benchmarks $(BENCH_ARGS)

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis .ruff_cache src/*.egg-info
