# Every target creates its venv itself; nothing needs to be installed by hand.
#
# Installs come from the lock, requirements/test.lock: every package of tvswarm and its
# `test` and `docs` extras (one lock serves `make test` and `make docs`), direct and
# transitive, pinned to one version with its hashes (written by `uv pip compile`;
# regenerate with `make lock`).  uv itself is pinned with hashes in
# requirements/uv.txt and installed into the venv by the venv's own pip; if that fails
# (no uv wheel for this platform) pip installs the same lock, more slowly.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-test
LOCK   := requirements/test.lock
UVLOCK := requirements/uv.txt
# pytest-xdist workers (one test file per worker: module fixtures are built once)
PYTEST_WORKERS ?= 2
PYTEST_ARGS ?=
PYTEST = -m pytest -q -n $(PYTEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

.PHONY: demo test docs test-latest test-oldest lock generated bench clean

# $(call venv,DIR): a fresh venv in DIR with the pinned uv in it (or none, if it cannot
# be installed: the caller then falls back to pip)
define venv
	$(PYTHON) -m venv $(1)
	$(1)/bin/python -m pip install --quiet --disable-pip-version-check --require-hashes \
	  -r $(UVLOCK) || echo "make: uv could not be installed; using pip" >&2
endef

# $(call install,DIR,REQUIREMENTS...): uv pip install into DIR's venv, else pip.  Both
# write the bytecode at install time (pip does by default, uv with --compile-bytecode):
# where PYTHONDONTWRITEBYTECODE is set, as on CI machines, every tvswarm command would
# otherwise compile SymPy from source again, about 2 s before its first result.
define install
	if [ -x $(1)/bin/uv ]; then \
	  $(1)/bin/uv pip install --quiet --compile-bytecode --python $(1)/bin/python $(2); \
	else \
	  $(1)/bin/python -m pip install --quiet --disable-pip-version-check $(2); \
	fi
endef

$(BIN)/python:
	$(call venv,$(VENV))

$(STAMP): $(BIN)/python $(LOCK) pyproject.toml
	$(call install,$(VENV),--require-hashes -r $(LOCK))
	$(call install,$(VENV),--no-deps -e .)
	$(BIN)/python -m compileall -q symbolic codegen verify > /dev/null
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/tvswarm paper --out out/paper --force

test: $(STAMP)
	$(BIN)/python $(PYTEST)

# The documentation site (mkdocs.yml, docs/) into site/, strict: a warning or a broken
# link is an error.  The reference pages are generated from the code at build time
# (docs/_gen/); the examples in the pages are run by `make test` (tests/conftest.py).
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/python -m mkdocs build --strict --quiet --site-dir site

# The lock for the Python the README names (3.11); run after changing a dependency in
# pyproject.toml, and to take newer versions (then `make test` before committing).
lock: $(BIN)/python
	@[ -x $(BIN)/uv ] || { echo "make lock needs uv (requirements/uv.txt)" >&2; exit 1; }
	$(BIN)/uv pip compile pyproject.toml --extra test --extra docs --generate-hashes --universal \
	  --python-version 3.11 --quiet -o $(LOCK)
	$(BIN)/uv pip compile requirements/uv.in --generate-hashes --universal \
	  --python-version 3.11 --quiet -o $(UVLOCK)

# The same suite on the newest versions that pyproject.toml allows (no lock), and on
# the lowest direct versions it allows (its lower bounds), each in a venv of its own.
test-latest:
	rm -rf .venv-latest
	$(call venv,.venv-latest)
	$(call install,.venv-latest,--upgrade -e '.[test]')
	.venv-latest/bin/python -m pip list --disable-pip-version-check 2>/dev/null | \
	  grep -iE '^(sympy|casadi|numpy|python-flint|matplotlib|tqdm|dask|distributed|hypothesis|pytest|atheris|import-linter) '
	.venv-latest/bin/python $(PYTEST)

test-oldest:
	rm -rf .venv-oldest
	$(call venv,.venv-oldest)
	@[ -x .venv-oldest/bin/uv ] || { echo "make test-oldest needs uv (--resolution lowest-direct)" >&2; exit 1; }
	.venv-oldest/bin/uv pip install --quiet --compile-bytecode --python .venv-oldest/bin/python \
	  --resolution lowest-direct -e '.[test]'
	.venv-oldest/bin/python -m pip list --disable-pip-version-check 2>/dev/null | \
	  grep -iE '^(sympy|casadi|numpy|python-flint|matplotlib|tqdm|dask|distributed|hypothesis|pytest|atheris|import-linter) '
	.venv-oldest/bin/python $(PYTEST)

generated: $(STAMP)
	$(BIN)/python -m codegen.regenerate

bench: $(STAMP)
	$(BIN)/python -m bench.run_all

clean:
	rm -rf $(VENV) .venv-latest .venv-oldest out build site
