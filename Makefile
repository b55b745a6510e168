# Two commands from a fresh clone: `make study` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= study-output

.PHONY: study test test-fast bench docs hydro clean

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

# The documentation site, built in strict mode (a warning fails it) into site/.
docs: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[docs]'
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict -d site

clean:
	rm -rf $(VENV) .pytest_cache build site *.egg-info src/*.egg-info $(OUT)
