# Build, package, test and reproduce the two FMI 2.0 co-simulation FMUs.
#
#   make reproduce   build both FMUs and run the paper's scenarios (results/)
#   make test        every check: rustfmt, clippy, cargo tests, the FMUs, pytest
#   make pin         re-pin the reported figures (tests/baseline/) and regenerate the docs
#
# Needs: a Rust toolchain (cargo), python3 with venv, and libclang (Debian: libclang-dev) for the
# second importer's bindgen. `.ci/run` installs the system packages on a fresh machine. The FMUs'
# portable link step (zig, cargo-zigbuild) comes from PyPI with the venv.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c

CARGO  ?= cargo
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.requirements-installed
FMU_DIR := target/fmu
FMUS   := $(FMU_DIR)/TruckPlant.fmu $(FMU_DIR)/RolloverController.fmu
PYTEST_ARGS ?= -q

export PIP_DISABLE_PIP_VERSION_CHECK := 1
export PIP_NO_INPUT := 1

.PHONY: fit all venv build fmus fmus-check study pin pin-study mutants test fmt-check clippy cargo-test pytest reproduce bench clean distclean help

all: fmus

help:
	@sed -n '2,7p' Makefile

## Python virtual environment with the pinned requirements and the truckroll package (python/,
## installed editable: its code is used in place), idempotent (a stamp file).
venv: $(STAMP)

$(STAMP): requirements.txt python/pyproject.toml
	@echo "== venv: $(VENV) from requirements.txt, and the truckroll package (python/) editable"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e python
	touch $@

## Every crate of the workspace, release profile.
build:
	$(CARGO) build --release --workspace

## target/fmu/TruckPlant.fmu and target/fmu/RolloverController.fmu: the portable build
## (cargo-zigbuild and zig from the venv: glibc 2.17 symbol versions), stripped; the time stamp
## is the last commit's (or SOURCE_DATE_EPOCH). `make fmus PACKAGING_ARGS=--native` links with
## the host's toolchain and glibc instead (no venv needed for that).
PACKAGING_ARGS ?=
fmus: $(if $(findstring --native,$(PACKAGING_ARGS)),,venv)
	$(CARGO) run --release -p packaging -- $(PACKAGING_ARGS)

## rustfmt check (skipped with a message when the rustfmt component is missing).
fmt-check:
	@if $(CARGO) fmt --version >/dev/null 2>&1; then \
	  echo "== cargo fmt --check"; \
	  $(CARGO) fmt --all -- --check; \
	  $(CARGO) fmt --manifest-path tests/rust-import/Cargo.toml -- --check; \
	  $(CARGO) fmt --manifest-path tests/fmi-fuzz/Cargo.toml -- --check; \
	else \
	  echo "== SKIPPED cargo fmt: the rustfmt component is not installed (rustup component add rustfmt)"; \
	fi

## clippy, warnings are errors (skipped with a message when the clippy component is missing).
clippy:
	@if $(CARGO) clippy --version >/dev/null 2>&1; then \
	  echo "== cargo clippy -D warnings"; \
	  $(CARGO) clippy --workspace --all-targets -- -D warnings; \
	  $(CARGO) clippy --manifest-path tests/fmi-fuzz/Cargo.toml --all-targets -- -D warnings; \
	else \
	  echo "== SKIPPED cargo clippy: the clippy component is not installed (rustup component add clippy)"; \
	fi

## Rust unit and integration tests (release: the physics tests integrate seconds of driving).
cargo-test:
	@echo "== cargo test --workspace --release"
	$(CARGO) test --workspace --release

## The packaged archives against the Rust tables (fails, not skips, when an FMU is missing or stale).
fmus-check:
	@echo "== packaged FMUs vs the variable tables"
	PACKAGING_REQUIRE_FMUS=1 $(CARGO) test --release -p packaging

## The Python harness against the packaged FMUs.
pytest: venv
	@echo "== pytest"
	$(PY) -m pytest $(PYTEST_ARGS)

## Everything, in order. Every step runs (pytest only if the FMUs could be packaged), so one
## run shows all failures; exits non-zero if any step failed.
TEST_STEPS := fmt-check clippy cargo-test fmus fmus-check pytest
test:
	@failed=""; summary=""; \
	for step in $(TEST_STEPS); do \
	  if [ "$$step" = pytest ] && [[ " $$failed " == *" fmus "* ]]; then \
	    failed="$$failed pytest"; summary="$$summary\n  pytest      not run (no FMUs)"; continue; \
	  fi; \
	  echo; echo "=== make $$step"; start=$$SECONDS; \
	  if $(MAKE) --no-print-directory $$step; then res=ok; else res=FAILED; failed="$$failed $$step"; fi; \
	  summary="$$summary\n  $$(printf '%-11s %-6s %4d s' $$step $$res $$((SECONDS - start)))"; \
	done; \
	echo; printf "=== make test summary:$$summary\n"; \
	if [ -n "$$failed" ]; then echo "=== FAILED:$$failed"; exit 1; fi; \
	echo "=== all test steps passed"

## The main job: build the FMUs, write the SSP of the S1 loop, run the paper's scenarios, write
## results/ and print the table.
reproduce: venv fmus
	$(PY) -m truckroll.make_ssp --out $(FMU_DIR)/ClosedLoop.ssp
	$(PY) -m truckroll.reproduce --out results
	$(PY) -m truckroll.robustness --out results
	$(PY) -m truckroll.gen_docs --metrics results/metrics.json --robustness results/robustness.json
	@$(PY) -m truckroll.pin --metrics results/metrics.json || echo "== the figures moved from the pinned ones (above); if intended: make pin"

## Re-pin the reported figures after an intended change: a fresh `make reproduce`, then
## tests/baseline/metrics.json rewritten (the diff of what moved is printed) and the generated
## parts of docs/results.md and README.md rewritten from it. Commit the baseline and the docs.
pin: reproduce
	$(PY) -m truckroll.pin --metrics results/metrics.json --write
	$(PY) -c 'import json; d = json.load(open("results/robustness.json")); json.dump({"summary": d["summary"]}, open("tests/baseline/robustness.json", "w"), indent=1)'
	$(PY) -m truckroll.gen_docs --metrics tests/baseline/metrics.json

## Re-pin the crosswind study the docs quote (runs `make study` first).
pin-study: study
	$(PY) -m truckroll.pin --study results/crosswind_study.json
	$(PY) -m truckroll.gen_docs --metrics tests/baseline/metrics.json

## The critical-crosswind study (40-90 km/h, OFF/LQC/MPC) on a local Dask cluster;
## SCHEDULER=tcp://host:8786 uses an existing scheduler instead (unreachable: one line, exit 2).
## Prints the Dask dashboard's address, a progress bar, and the runs per second per core.
study: venv fmus
	$(PY) -m truckroll.study --out-dir results $(if $(SCHEDULER),--scheduler $(SCHEDULER),)

## Mutation testing (opt-in, not part of `make test`: slow on 2 cores): cargo-mutants on the
## physics, control and FMI-state files, one mutant at a time, niced; report in target/mutants/
## (mutants.out/caught.txt, missed.txt, timeout.txt). Installs cargo-mutants from crates.io if
## missing. Narrow it with MUTANTS_FILES='fmi2/src/snapshot.rs', extra flags with MUTANTS_ARGS
## (e.g. MUTANTS_ARGS='--list' to only list the mutants, or '-j 2').
MUTANTS_FILES ?= fmu-plant/src/dynamics.rs fmu-plant/src/loads.rs fmu-plant/src/tyre.rs \
  fmu-plant/src/wind.rs fmu-controller/src/linear_model.rs fmu-controller/src/c2d.rs \
  fmu-controller/src/dare.rs fmu-controller/src/lqc.rs fmu-controller/src/observer/mod.rs \
  fmu-controller/src/observer/place.rs fmu-controller/src/controller/mod.rs \
  fmu-controller/src/controller/actuation.rs fmu-controller/src/controller/design.rs \
  fmu-controller/src/controller/lqc.rs fmu-controller/src/controller/mpc.rs \
  fmu-controller/src/controller/servo.rs fmi2/src/snapshot.rs fmi2/src/machine.rs \
  fmi2/src/instance.rs
MUTANTS_ARGS ?=
mutants:
	@command -v cargo-mutants >/dev/null 2>&1 || $(CARGO) install cargo-mutants --locked
	nice -n 19 $(CARGO) mutants --profile release --no-shuffle -j 1 --output target/mutants \
	  $(foreach f,$(MUTANTS_FILES),--file $(f)) $(MUTANTS_ARGS)

## Every bench_* binary of the workspace (bench_plant, bench_mpc, bench_controller, ...).
bench:
	@benches=$$($(CARGO) metadata --no-deps --format-version 1 | $(PYTHON) -c \
	  'import json,sys; m=json.load(sys.stdin); print(" ".join(p["name"]+":"+t["name"] for p in m["packages"] for t in p["targets"] if "bin" in t["kind"] and t["name"].startswith("bench_")))'); \
	if [ -z "$$benches" ]; then echo "no bench_* binaries in the workspace"; exit 0; fi; \
	for pb in $$benches; do \
	  echo "== bench $${pb#*:} (package $${pb%%:*})"; \
	  $(CARGO) run --release -p "$${pb%%:*}" --bin "$${pb#*:}"; \
	done

clean:
	$(CARGO) clean
	rm -rf results tests/rust-import/target .pytest_cache tests/__pycache__ python/truckroll/__pycache__ python/truckroll/fit/__pycache__ python/build python/*.egg-info

distclean: clean
	rm -rf $(VENV)

## Fit the controller's internal model to a truck FMU (docs/fit.md):
##   make fit PLANT=path/to/truck.fmu [PLANT_PARAMS=truck.ssv] [FIT_OUT=results/fit]
FIT_OUT ?= results/fit
fit: venv fmus
	@test -n "$(PLANT)" || { echo "usage: make fit PLANT=path/to/truck.fmu [PLANT_PARAMS=truck.ssv]"; exit 2; }
	$(PY) -m truckroll.fit --plant $(PLANT) --out $(FIT_OUT) $(if $(PLANT_PARAMS),--plant-params $(PLANT_PARAMS),)
