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

test: $(STAMP) browser lint
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/hiro bench all

clean:
	rm -rf $(VENV) build *.egg-info
