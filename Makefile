# The two commands of the quick start: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install browser bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

# Debian's Chromium and ChromeDriver for the viewer tests (needs root; skipped with a reason otherwise).
browser:
	@bash scripts/install-browser.sh || echo "browser: not installed; viewer browser tests will be skipped"

demo: $(STAMP)
	$(BIN)/hiro demo

test: $(STAMP) browser
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/hiro bench all

clean:
	rm -rf $(VENV) build *.egg-info
