# softstep: the two set-up commands are `make demo` and `make test`.
.PHONY: demo test check test-rust test-web test-python bench bench-plot bench-python bench-web bench-lab presets-sweep bench-import fuzz scenes figures showcase setup

CARGO ?= cargo
SOFTSTEP = target/release/softstep
PORT ?= 8080

## demo: build the wasm engine and the sandbox page, then serve it on http://127.0.0.1:$(PORT)
demo: setup
	scripts/build-web.sh
	$(CARGO) build --release -p softstep-cli
	@$(MAKE) --no-print-directory showcase
	@echo "softstep sandbox: open http://127.0.0.1:$(PORT)/  (Ctrl-C stops the server)"
	$(SOFTSTEP) serve --port $(PORT)

## showcase: the column's lesson in three lines (gona-blow under euler, midpoint, rk4)
showcase:
	@$(CARGO) build -q --release -p softstep-cli
	@for m in euler midpoint rk4; do \
	  $(SOFTSTEP) run gona-blow --integrator $$m --dt 0.01 --duration 100 --json > target/showcase-$$m.json; \
	  python3 -c "import json; r = json.load(open('target/showcase-$$m.json')); \
print(f\"gona-blow, {r['integrator']:>8} at dt 0.01: \" + (f\"EXPLODES at t = {r['exploded_at']:.2f} s ({r['reason']})\" if r['exploded'] else f\"stable for 100 s, {r['force_evaluations']} force evaluations\"))"; \
	done

## test: install what the tests need, then formatting, lints, every Rust test, the browser tests
## and the Python package's tests
test: setup check test-rust test-web test-python

setup:
	scripts/setup.sh

check:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

test-rust:
	$(CARGO) test --workspace --profile ci

test-web:
	scripts/test-web.sh

## test-python: build the wheel into target/py-venv (packages from PyPI) and run python/tests
test-python:
	scripts/test-python.sh

## bench: spring evaluations per second against the C yardsticks (serial and OpenMP, lattice-N,
## RK4), side by side; appends a CSV row per size and thread count to bench/results/local.csv
## (SIZES="10 20 40" THREADS="1 2" ROUNDS=5 STEPS=200 OUT=...)
bench:
	scripts/bench.sh

## bench-plot: cost per spring against springs, 1 and 2 threads beside the C programs, from the CSV
bench-plot:
	@$(CARGO) build -q --release -p softstep-cli
	$(SOFTSTEP) figures --bench $(or $(CSV),bench/results/local.csv) --only bench-scaling --out target/figures

## bench-web: jello-10 in headless Chromium against the native engine, cloth-32 as a surface with the timeline recording, and the timeline's memory over a 5-minute run (TIMELINE_SECONDS=0 skips it)
bench-web: setup
	scripts/bench-web.sh

## bench-python: 10,000 box-good runs through softstep.sweep against softstep sweep (both built as release), and Dask 2 workers against 1
bench-python:
	$(CARGO) build -q --release -p softstep-cli
	SOFTSTEP_CLI=$(SOFTSTEP) $$(PY_PROFILE=release scripts/build-python.sh) scripts/bench-python.py

## bench-lab: dormand-prince against SciPy's RK45 on the Brusselator; dop853 against SciPy's DOP853
## on the Brusselator and the e = 0.9 Kepler orbit at tol 1e-10..1e-12; radau5 against SciPy's Radau
## on Robertson, Van der Pol (mu = 1e6), HIRES and the Brusselator line (SciPy in target/bench-venv)
bench-lab:
	python3 scripts/bench-brusselator.py
	python3 scripts/bench-dop853.py
	python3 scripts/bench-stiff.py

## presets-sweep: every offered size of the sized presets for 10 s under its own integrator and step (about an hour on a busy 2-core machine: jello-24 and lattice-24 are the long ones)
presets-sweep:
	$(CARGO) build -q --release -p softstep-cli
	python3 scripts/presets-sweep.py $(SOFTSTEP)

## bench-import: `softstep import --connect k-nearest=12` on 10^6 scattered points (N=, K= to change)
bench-import:
	scripts/bench-import.sh

## fuzz: each cargo-fuzz target (scene JSON, OBJ, URL parameters, CLI numbers) for FUZZ_SECONDS (default 60)
fuzz:
	scripts/fuzz.sh

## scenes: rewrite scenes/*.json from the built-in presets
scenes:
	$(CARGO) build -q --release -p softstep-cli
	for s in $$($(SOFTSTEP) scenes | sed -n 's/^Kept as files under scenes\/: //p' | tr -d ','); do \
	  $(SOFTSTEP) scene $$s > scenes/$$s.json; done
