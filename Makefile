# Two commands from a fresh clone: `make study` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= study-output

.PHONY: study test test-fast bench hydro clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

study: $(VENV)/.installed
	$(VENV)/bin/wectune study --out $(OUT)

test: $(VENV)/.installed
	$(PY) -m pytest

# Local iteration: skips tests marked slow (they still run in `make test` and CI).
test-fast: $(VENV)/.installed
	$(PY) -m pytest --skip-slow

bench: $(VENV)/.installed
	$(PY) benchmarks/run_all.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info src/*.egg-info $(OUT)
