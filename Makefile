# The two commands of the quick start: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install browser lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# Debian's Chromium and ChromeDriver for the viewer tests (needs root). Without them the viewer's
# browser tests skip with the reason, except under CI=true (.ci/run), where a failed install fails.
browser:
	@bash scripts/install-browser.sh || { \
	  if [ "$${CI:-}" = "true" ]; then echo "browser: install failed and CI=true: the viewer browser tests must run" >&2; exit 1; fi; \
	  echo "browser: not installed; the viewer browser tests will be skipped (reason above)"; }

lint: $(STAMP)
	$(BIN)/python -m ruff check .

demo: $(STAMP)
	$(BIN)/hiro demo

# The suite on JOBS pytest-xdist workers (the machine has 2 cores). One BLAS thread per worker:
# two workers each running OpenBLAS's threads on 2 cores made single tests 2-5x slower (measured).
JOBS ?= 2
test: $(STAMP) browser lint
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest -q -n $(JOBS)

bench: $(STAMP)
	$(BIN)/hiro bench all

clean:
	rm -rf $(VENV) build *.egg-info
