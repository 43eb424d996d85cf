# Two entry points do all the set-up on a fresh machine:
#   make run    -> main job on the embedded default
#   make test   -> the test suite
#   make docs   -> the documentation site in docs/_build/html (gallery run; after `make run`
#                  its data come from the scene cache); `make docs-fast` skips the gallery
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean system docs docs-fast check-paraview

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[all]"
	@bash .ci/system-deps.sh || true
	@$(BIN)/python -m intercalate.render --check >/dev/null 2>&1 \
		|| echo "warning: off-screen rendering unavailable: run '$(BIN)/python -m intercalate.render --check'"
	touch $(STAMP)

# The docs extra, for a .venv made before it existed (`all` includes it).
$(VENV)/.docs-installed: $(STAMP)
	$(BIN)/python -c "import sphinx, numpydoc, myst_parser, pydata_sphinx_theme, sphinx_gallery" \
		2>/dev/null || $(BIN)/pip install --quiet -e ".[docs]"
	touch $@

DOCS_OPTS ?=
docs: $(VENV)/.docs-installed
	$(BIN)/python -m sphinx -b html -j auto $(DOCS_OPTS) docs docs/_build/html
	@echo "site: docs/_build/html/index.html"

docs-fast: $(VENV)/.docs-installed
	$(BIN)/python -m sphinx -b html -j auto -D plot_gallery=0 $(DOCS_OPTS) docs docs/_build/html
	@echo "site (gallery not run): docs/_build/html/index.html"

run: $(STAMP)
	$(BIN)/intercalate run

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check src tests gallery benchmarks
	$(BIN)/ruff format --check src tests gallery benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py

# The exported T1 path read by ParaView itself (pvpython under a virtual X server); installs
# Debian's paraview and xvfb through .ci/paraview-deps.sh when run as root.
PV_OUT ?= /tmp/intercalate-pv
check-paraview: $(STAMP)
	@bash .ci/paraview-deps.sh
	$(BIN)/intercalate export $(PV_OUT)/t1.pvd --cells 64 --seed 1 --edge 0 -K 6
	xvfb-run -a pvpython benchmarks/check_paraview.py $(PV_OUT)/t1.pvd

clean:
	rm -rf $(VENV) build *.egg-info docs/_build docs/api docs/gallery
