# wovenflow — self-documenting Makefile: `make help` lists the targets.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help
MAKEFLAGS += --no-builtin-rules

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
APT_PACKAGES := calculix-ccx

.PHONY: help install lint test demo bench schemas clean

help: ## Show this help
	@grep -hE '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | awk 'BEGIN {FS = ":.*?## "}; {printf "  %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@if ! command -v ccx >/dev/null 2>&1; then \
	  echo "installing Debian packages: $(APT_PACKAGES)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] && echo "" || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(APT_PACKAGES) >/dev/null; \
	fi
	@command -v ccx >/dev/null || { echo "ccx (CalculiX) is required and could not be installed" >&2; exit 1; }
	@touch $(STAMP)

install: $(STAMP) ## Create .venv, install wovenflow with dev extras and CalculiX (apt-get)

lint: $(STAMP) ## ruff, import-linter layer contracts, mypy (runtime, config), schema freshness
	$(BIN)/ruff check src tests
	$(BIN)/lint-imports --no-cache
	$(BIN)/mypy
	$(BIN)/wovenflow schema --check

test: $(STAMP) lint ## Lint, then the whole test-suite (benchmarks excluded)
	$(BIN)/pytest tests --ignore=tests/benchmarks -q -p no:cacheprovider

demo: $(STAMP) ## Run workflows/plain_weave.yaml and say where the outputs are
	$(BIN)/wovenflow run workflows/plain_weave.yaml --out out/plain_weave
	@echo "outputs: $$(pwd)/out/plain_weave"

bench: $(STAMP) ## Benchmarks (tests/benchmarks, the paper cell): table + benchmarks.json; BENCH_ARGS=--quick for a short run
	$(BIN)/python tests/benchmarks/run_benchmarks.py $(BENCH_ARGS)

schemas: $(STAMP) ## Write data_schemas/*.json from the models
	$(BIN)/wovenflow schema

clean: ## Remove the venv, the store and outputs
	rm -rf $(VENV) .wovenflow out
