# sphlab: `make run` starts the whole service on one machine, `make test` runs every test.
SHELL := /bin/bash
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
# compiled plans are cached outside the checkout, so a fresh clone on the same machine reuses them
export NUMBA_CACHE_DIR ?= $(HOME)/.cache/sphlab/numba
# (the Celery workers choose their own threading layer in sphapi.launcher; tests and the CLI use Numba's
# default: workqueue costs ~0.4 ms per parallel region, 4.8 ms against 0.044 ms per step of a 40-particle run)

.PHONY: venv frontend fields browser run test test-core clean

# runtime (requirements.lock) plus test tools (requirements-dev.lock); the Docker image has only the runtime
$(BIN)/activate: requirements.lock requirements-dev.lock pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -r requirements-dev.lock
	$(BIN)/pip install -q --no-deps -e .
	touch $(BIN)/activate

venv: $(BIN)/activate

frontend: venv
	@if [ -f frontend/package.json ]; then cd frontend && npm ci --no-audit --no-fund && npm run build; fi

# the viewer's field list, written from the field registry (tests/core/test_fields.py checks that it is current)
fields: venv
	$(BIN)/python -m sphcore.fields > frontend/src/fields.json

browser:
	@command -v chromium >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

run: venv frontend
	$(BIN)/python -m sphapi.launcher

# the solver tests (on both cores, one Numba thread each) and the service and browser tests (which start their own
# servers and wait on them much of the time) run side by side. The solver tests run in their own session whose
# scheduler autogroup is at nice 19, so that the browser (its own autogroup) and the servers get a core whenever
# their frame-rate and latency checks need one; the solver tests' log follows the service tests'.
test: venv frontend browser
	@mkdir -p test-artifacts; \
	setsid -w sh -c 'echo 19 > /proc/self/autogroup 2>/dev/null; exec nice -n 19 env NUMBA_NUM_THREADS=1 \
	  $(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=15 tests/core tests/stability' \
	  > test-artifacts/solver-tests.log 2>&1 & solver=$$!; \
	$(BIN)/python -m pytest -q --durations=15 tests/service tests/frontend; service=$$?; \
	wait $$solver; status=$$?; echo "== solver and stability tests (tests/core tests/stability)"; \
	cat test-artifacts/solver-tests.log; exit $$(( service != 0 || status != 0 ))

test-core: venv
	$(BIN)/python -m pytest -q tests/core

clean:
	rm -rf $(VENV) .numba_cache var frontend/dist frontend/node_modules
