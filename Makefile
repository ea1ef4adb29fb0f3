# patterngen: every target is idempotent; `make test` and `make demo` set up on first use.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
LOCK   := requirements/constraints.txt
EXTRAS := lmi,test,fast,sweep,docs

.PHONY: setup test test-perturbed test-explore test-latest lock soak demo docs docs-clean lint format bench clean

setup: $(STAMP)

# --quiet hides pip's progress; PIP_DISABLE_PIP_VERSION_CHECK its "new release" notice
# the versions pinned in $(LOCK) (see its header; `make test-latest` for the newest)
$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	PIP_DISABLE_PIP_VERSION_CHECK=1 $(BIN)/python -m pip install --quiet --upgrade pip
	PIP_DISABLE_PIP_VERSION_CHECK=1 $(BIN)/python -m pip install --quiet -c $(LOCK) -e '.[$(EXTRAS)]'
	touch $(STAMP)

test: setup
	HYPOTHESIS_PROFILE=ci $(BIN)/python -m pytest -q

# the whole suite with every random problem moved at the rounding level (1e-13 relative,
# tests/conftest.py): the last bits differ as on another CPU, BLAS or thread count
PERTURB ?= 1
test-perturbed: setup
	PATTERNGEN_PERTURB=$(PERTURB) HYPOTHESIS_PROFILE=ci $(BIN)/python -m pytest -q

# new random draws every run (the suite above is derandomized and cannot flake)
test-explore: setup
	HYPOTHESIS_PROFILE=explore $(BIN)/python -m pytest -q $(PYTEST_ARGS)

# the suite against the newest releases (no constraints), in its own .venv-latest
test-latest:
	test -x .venv-latest/bin/python || $(PYTHON) -m venv .venv-latest
	PIP_DISABLE_PIP_VERSION_CHECK=1 .venv-latest/bin/python -m pip install --quiet --upgrade pip
	PIP_DISABLE_PIP_VERSION_CHECK=1 .venv-latest/bin/python -m pip install --quiet --upgrade -e '.[$(EXTRAS)]'
	HYPOTHESIS_PROFILE=ci .venv-latest/bin/python -m pytest -q

# rewrite $(LOCK) from the current .venv (after a deliberate upgrade), keeping its header
lock: setup
	grep '^#' $(LOCK) > $(LOCK).new
	$(BIN)/python -m pip freeze --exclude-editable >> $(LOCK).new
	mv $(LOCK).new $(LOCK)

# ≥ 10⁴ random problems, each returned cost checked independently; counts → RESULTS.md
soak: setup
	$(BIN)/python -m benchmarks.soak $(SOAK_ARGS)
	$(BIN)/python -m benchmarks.soak_scale $(SOAK_SCALE_ARGS)

# the documentation site: Sphinx, warnings as errors, the gallery (examples/) executed
docs: setup
	MPLBACKEND=Agg $(BIN)/python -m sphinx -W --keep-going -b html -q docs docs/_build/html
	@echo "docs: open docs/_build/html/index.html"

docs-clean:
	rm -rf docs/_build docs/auto_examples docs/api/generated docs/_generated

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
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e '.[bench]'
	$(BIN)/python -m benchmarks $(BENCH_ARGS)

clean: docs-clean
	rm -rf $(VENV) .venv-latest .pytest_cache .hypothesis .ruff_cache src/*.egg-info
