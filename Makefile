# Two entry points do all the set-up on a fresh machine:
#   make run    -> main job on the embedded default
#   make test   -> the test suite
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench clean system

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[all]"
	@bash .ci/system-deps.sh || true
	@$(BIN)/python -m intercalate.render --check >/dev/null 2>&1 \
		|| echo "warning: off-screen rendering unavailable: run '$(BIN)/python -m intercalate.render --check'"
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/intercalate run

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check src tests gallery benchmarks
	$(BIN)/ruff format --check src tests gallery benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_core.py

clean:
	rm -rf $(VENV) build *.egg-info
