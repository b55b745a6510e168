# Two commands from a fresh clone: `make study` and `make test`.
# `make study` installs what the study needs and nothing else; `make test` adds the test
# extras (every optional dependency, the cross-checks, the docs tools and the notebooks' kernel).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= study-output

.PHONY: study test test-fast bench docs hydro clean

$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	touch $@

# the study: wectune and its core dependencies only
$(VENV)/.installed: pyproject.toml $(VENV)/.created
	$(PY) -m pip install --quiet -e .
	touch $@

# the tests and benchmarks: the test extras too
$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

$(VENV)/.installed-docs: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[docs]'
	touch $@

study: $(VENV)/.installed
	$(VENV)/bin/wectune study --out $(OUT)

test: $(VENV)/.installed-test
	$(PY) -m pytest

# Local iteration: skips tests marked slow (they still run in `make test` and CI).
test-fast: $(VENV)/.installed-test
	$(PY) -m pytest --skip-slow

bench: $(VENV)/.installed-test
	$(PY) benchmarks/run_all.py

# The documentation site, built in strict mode (a warning fails it) into site/.
docs: $(VENV)/.installed-docs
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict -d site

clean:
	rm -rf $(VENV) .pytest_cache build site *.egg-info src/*.egg-info $(OUT)
