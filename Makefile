# Two entry points: `make run` (the main job) and `make test` (the suite).
# Both create .venv with Python 3.11+ and install the project idempotently.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test test-fast lint bench

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/lfd-studio serve

# Two stages. First the soak (marked slow), which measures real time and leaves most
# of the second core idle, with the in-process modules beside it (marked beside_soak:
# no server, browser or worker pool; about as long on one core); the soak's output
# follows theirs. Then everything else on TEST_WORKERS workers, a whole module each (the
# in-process app's modules together), the longest modules first (tests/conftest.py),
# printing the 15 slowest tests. One worker more than the cores: the browser tests
# spend much of their time waiting on real-time runs.
TEST_WORKERS ?= $(shell echo $$(( $$(nproc) + 1 )))
XDIST := -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder
SOAK_LOG := .pytest-soak.log
# The soak's module: the first stage collects only it (collecting every module took 7 s
# of CPU before the soak could start); the second stage runs any other slow test.
SOAK := tests/app/test_hardening_soak.py
# The modules beside it (BESIDE_SOAK in tests/conftest.py), collected alone too.
BESIDE = $(shell $(BIN)/python -c 'from tests.conftest import BESIDE_SOAK as b; print(*("tests/" + p for p in b))')

test: $(STAMP)
	bash scripts/ensure-chromium.sh
	$(BIN)/python -m pytest -q -m slow -p no:cacheprovider $(SOAK) > $(SOAK_LOG) 2>&1 & soak=$$!; \
	$(BIN)/python -m pytest -q -m "beside_soak and not slow" --durations=5 $(BESIDE); beside=$$?; \
	wait $$soak; rc=$$?; echo "--- the soak:"; cat $(SOAK_LOG); rm -f $(SOAK_LOG); \
	test $$beside -eq 0 && test $$rc -eq 0
	$(BIN)/python -m pytest -q $(XDIST) -m "not beside_soak" --deselect $(SOAK) --durations=15

# The quick loop: no soak, no browser.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q $(XDIST) -m "not slow and not browser"

lint: $(STAMP)
	$(BIN)/ruff check . && $(BIN)/ruff format --check . && $(BIN)/pyright

bench: $(STAMP)
	$(BIN)/lfd-studio bench sim --json
